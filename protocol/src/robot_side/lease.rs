//! One owner at a time: the commanding modes (impedance, torque) are leased through the mode queryable.
//!
//! zenoh samples carry no authenticated sender, so the lease is an id the robot hands its holder in the
//! mode reply and that every command must carry ([`crate::msg::robot::RobotCommand::lease`]). The rules:
//!
//! * A request that changes nothing (no mode, no reset) only reads the status: anyone may.
//! * While a lease is held, only a request carrying its id may change the mode or reset; anyone else is
//!   refused (`leased`), the refusal naming the holder.
//! * Unleased, taking a commanding mode needs an `owner`; the robot grants a fresh id. Hold and teach need
//!   none (nothing streams setpoints there).
//! * The lease lives exactly as long as the robot stays in a commanding mode: the holder leaving them
//!   (hold, teach), a watchdog or a lost link frees it ([`Lease::follow`]).
//! * While held, a command without its id is refused and never takes effect; unleased, a command naming a
//!   lease is refused (its holder lost it, e.g. to the watchdog), one naming none may step the clock.
//!
//! The id keeps a second client from driving the arm by mistake (two executors, a stale one after a
//! watchdog); it is not a secret from a client that reads the command key (access control is zenoh's).

use std::hash::{BuildHasher, Hasher};
use std::time::{Duration, Instant};

use crate::msg::kind::LEASED;
use crate::msg::robot::{ModeRequest, ModeStatus, RobotMode};
use crate::msg::ErrorReply;

use super::clock::mode_is_commanded;
use super::command_check::CommandError;

/// Longest owner name accepted [bytes] (it is echoed in every refusal and status).
pub const MAX_OWNER_LEN: usize = 200;

/// Who holds the lease.
#[derive(Clone, Debug, PartialEq)]
pub struct Holder {
    pub owner: String,
    pub id: u64,
    /// When it was granted, and when the holder was last heard (a command or a request with the id).
    pub since: Instant,
    pub heard: Instant,
}

/// The robot's lease: none or one holder. Pure bookkeeping, fed by the robot's control thread.
#[derive(Debug)]
pub struct Lease {
    holder: Option<Holder>,
    /// State of the id generator (splitmix64, seeded from the OS's per-process random hasher keys), so
    /// that ids differ from run to run and robot to robot and a client cannot guess the next one.
    ids: u64,
}

impl Default for Lease {
    fn default() -> Self {
        Self::new()
    }
}

impl Lease {
    pub fn new() -> Self {
        let mut h = std::collections::hash_map::RandomState::new().build_hasher();
        h.write_u128(
            std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH).unwrap_or_default().as_nanos(),
        );
        Self { holder: None, ids: h.finish() }
    }

    pub fn holder(&self) -> Option<&Holder> {
        self.holder.as_ref()
    }

    /// A fresh id: nonzero (0 means "no lease") and below 2⁵³, so that JSON readers whose numbers are
    /// doubles keep it exact.
    fn next_id(&mut self) -> u64 {
        loop {
            self.ids = self.ids.wrapping_add(0x9e37_79b9_7f4a_7c15);
            let mut z = self.ids;
            z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
            z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
            z ^= z >> 31;
            let id = z & ((1u64 << 53) - 1);
            if id != 0 {
                return id;
            }
        }
    }
}

fn refusal(holder: &Holder, what: &str, now: Instant) -> ErrorReply {
    ErrorReply::new(
        LEASED,
        format!(
            "{what} refused: the robot is leased to `{}` (for {:.1} s); only requests carrying its lease \
                 may change the mode or reset. Wait for it to finish (it returns the arm to hold) or for \
                 the robot's watchdog to free the lease",
            holder.owner,
            now.saturating_duration_since(holder.since).as_secs_f64()
        ),
    )
}

impl Lease {
    /// Whether `req` may be applied now (before the robot applies it). A request carrying the lease in
    /// force counts as hearing from its holder.
    pub fn admit(&mut self, req: &ModeRequest, now: Instant) -> Result<(), ErrorReply> {
        let changes = req.mode.is_some() || req.reset.is_some();
        if let Some(holder) = self.holder.as_mut() {
            if req.lease == Some(holder.id) {
                holder.heard = now;
                return Ok(());
            }
            if !changes {
                return Ok(());
            }
            let what = match (req.mode, &req.reset) {
                (Some(m), _) => format!("switching to {}", m.as_str()),
                _ => "reset".to_string(),
            };
            return Err(refusal(holder, &what, now));
        }
        if let Some(mode) = req.mode.filter(|m| mode_is_commanded(*m)) {
            match req.owner.as_deref().map(str::trim) {
                None | Some("") => {
                    return Err(ErrorReply::new(
                        "bad_request",
                        format!(
                            "{} mode is leased to one owner at a time: name yourself in `owner`, then send \
                             the reply's `lease` in every command",
                            mode.as_str()
                        ),
                    ))
                }
                Some(o) if o.len() > MAX_OWNER_LEN || o.chars().any(char::is_control) => {
                    return Err(ErrorReply::new(
                        "bad_request",
                        format!("`owner` must be printable and at most {MAX_OWNER_LEN} bytes"),
                    ))
                }
                Some(_) => {}
            }
        }
        Ok(())
    }

    /// After the robot applied an admitted `req` and is now in `mode`: grant the lease to a new owner of
    /// a commanding mode, or free it when the robot left them. Returns the id the reply carries (the
    /// requester holds the lease).
    pub fn settle(&mut self, req: &ModeRequest, mode: RobotMode, now: Instant) -> Option<u64> {
        if !mode_is_commanded(mode) {
            self.free();
            return None;
        }
        match &self.holder {
            Some(h) if req.lease == Some(h.id) => Some(h.id),
            Some(_) => None,
            None if req.mode.is_some() => {
                let owner = req.owner.as_deref().unwrap_or_default().trim().to_string();
                let id = self.next_id();
                tracing::info!("lease {id:#x} granted to `{owner}` ({})", mode.as_str());
                self.holder = Some(Holder { owner, id, since: now, heard: now });
                Some(id)
            }
            None => None,
        }
    }

    /// The robot is in `mode` (after a watchdog, a lost link, a fault): outside the commanding modes the
    /// lease is freed. Returns the holder it had.
    pub fn follow(&mut self, mode: RobotMode) -> Option<Holder> {
        if mode_is_commanded(mode) {
            None
        } else {
            self.free()
        }
    }

    fn free(&mut self) -> Option<Holder> {
        let h = self.holder.take();
        if let Some(h) = &h {
            tracing::info!("lease {:#x} of `{}` freed", h.id, h.owner);
        }
        h
    }

    /// Whether a command carrying `lease` may act: Ok when it carries the lease in force (its holder is
    /// heard), or when the robot is unleased and it names none. Refused otherwise.
    pub fn check_command(&mut self, lease: u64, now: Instant) -> Result<(), CommandError> {
        match &mut self.holder {
            Some(h) if h.id == lease => {
                h.heard = now;
                Ok(())
            }
            Some(h) => Err(CommandError::NotLeaseHolder { lease, owner: h.owner.clone() }),
            None if lease == 0 => Ok(()),
            None => Err(CommandError::LeaseNotHeld { lease }),
        }
    }

    /// The holder has not been heard for longer than `timeout` (the lease watchdog is due).
    pub fn silent(&self, now: Instant, timeout: Duration) -> bool {
        self.holder.as_ref().is_some_and(|h| now.saturating_duration_since(h.heard) > timeout)
    }

    /// Fill the lease fields of a status reply; `id` is the lease to show (the requester's own).
    pub fn annotate(&self, status: &mut ModeStatus, id: Option<u64>) {
        status.lease_owner = self.holder.as_ref().map(|h| h.owner.clone());
        status.lease = id;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn req(mode: Option<RobotMode>, owner: Option<&str>, lease: Option<u64>) -> ModeRequest {
        ModeRequest { mode, reset: None, owner: owner.map(str::to_string), lease }
    }

    #[test]
    fn one_owner_at_a_time_and_the_refusal_names_the_holder() {
        let t0 = Instant::now();
        let mut l = Lease::new();
        let a = req(Some(RobotMode::Impedance), Some("executor-a"), None);
        l.admit(&a, t0).unwrap();
        let id = l.settle(&a, RobotMode::Impedance, t0).expect("granted");
        assert_ne!(id, 0);
        assert!(id < 1 << 53);
        // A second client asking for a commanding mode, or any change, is refused naming the holder.
        for other in [
            req(Some(RobotMode::Impedance), Some("executor-b"), None),
            req(Some(RobotMode::Hold), None, None),
            req(Some(RobotMode::Torque), Some("executor-b"), Some(id ^ 1)),
            ModeRequest::reset(&[0.0; 7]),
        ] {
            let e = l.admit(&other, t0).unwrap_err();
            assert_eq!(e.kind, LEASED);
            assert!(e.error.contains("`executor-a`"), "{}", e.error);
        }
        // Reading the status is anyone's.
        l.admit(&ModeRequest::default(), t0).unwrap();
        // The holder's commands act, anyone else's are refused.
        assert_eq!(l.check_command(id, t0), Ok(()));
        assert!(matches!(l.check_command(0, t0), Err(CommandError::NotLeaseHolder { .. })));
        assert!(l.check_command(id + 1, t0).unwrap_err().to_string().contains("executor-a"));
        // The holder switches between commanding modes and keeps its lease; hold frees it.
        let torque = req(Some(RobotMode::Torque), None, Some(id));
        l.admit(&torque, t0).unwrap();
        assert_eq!(l.settle(&torque, RobotMode::Torque, t0), Some(id));
        let hold = req(Some(RobotMode::Hold), None, Some(id));
        l.admit(&hold, t0).unwrap();
        assert_eq!(l.settle(&hold, RobotMode::Hold, t0), None);
        assert!(l.holder().is_none());
        // Its stale id is refused now; a command naming none may step.
        assert_eq!(l.check_command(id, t0), Err(CommandError::LeaseNotHeld { lease: id }));
        assert_eq!(l.check_command(0, t0), Ok(()));
        // The next owner gets another id.
        let b = req(Some(RobotMode::Impedance), Some("executor-b"), None);
        l.admit(&b, t0).unwrap();
        let id_b = l.settle(&b, RobotMode::Impedance, t0).unwrap();
        assert_ne!(id_b, id);
    }

    #[test]
    fn a_commanding_mode_needs_an_owner_hold_and_teach_do_not() {
        let t0 = Instant::now();
        let mut l = Lease::new();
        assert_eq!(
            l.admit(&req(Some(RobotMode::Impedance), None, None), t0).unwrap_err().kind,
            "bad_request"
        );
        assert!(l.admit(&req(Some(RobotMode::Torque), Some("  "), None), t0).is_err());
        assert!(l.admit(&req(Some(RobotMode::Torque), Some("a\nb"), None), t0).is_err());
        let long = "x".repeat(MAX_OWNER_LEN + 1);
        assert!(l.admit(&req(Some(RobotMode::Torque), Some(&long), None), t0).is_err());
        let teach = req(Some(RobotMode::Teach), None, None);
        l.admit(&teach, t0).unwrap();
        assert_eq!(l.settle(&teach, RobotMode::Teach, t0), None);
        assert!(l.holder().is_none());
    }

    #[test]
    fn the_watchdog_sees_silence_and_a_robot_leaving_the_commanding_modes_frees_the_lease() {
        let t0 = Instant::now();
        let s = Duration::from_millis;
        let mut l = Lease::new();
        let a = req(Some(RobotMode::Impedance), Some("a"), None);
        let id = l.settle(&a, RobotMode::Impedance, t0).unwrap();
        assert!(!l.silent(t0 + s(900), s(1000)));
        assert!(l.silent(t0 + s(1001), s(1000)));
        l.check_command(id, t0 + s(1001)).unwrap();
        assert!(!l.silent(t0 + s(1500), s(1000)), "a command is hearing from the holder");
        assert_eq!(l.follow(RobotMode::Impedance), None);
        assert_eq!(l.follow(RobotMode::Hold).map(|h| h.owner), Some("a".into()));
        assert!(!l.silent(t0 + s(9000), s(1000)), "nobody to watch");
    }
}
