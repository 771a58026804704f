//! The entry of the fuzz target `fri_msr_datagram` (`fuzz/`), which the suite replays over its kept inputs
//! (`tests/fuzz_replay.rs`): a datagram on the bridge's FRI port, taken the way the bridge takes it.

use std::net::SocketAddr;

use fri::{CmdData, MsrData, DOF};
use protocol::msg::robot::{ClockMode, JointLimits, ModeRequest, RobotDynamics, RobotMode, RobotState};

use crate::bridge::{Bridge, BridgeSettings};
use crate::link::{Link, Packet};

/// A datagram from the KRC's address: judged and decoded by the [`Link`]; a packet it accepts goes through
/// the [`Bridge`] (state, model terms, the answer, a switch to impedance) as every cycle does. Whatever
/// the bytes, nothing may panic and every value published must be what the packet carried.
pub fn msr_datagram(data: &[u8]) {
    let limits = vec![JointLimits { lower: -2.9, upper: 2.9, velocity: 1.9, effort: 176.0 }; DOF];
    let names = (0..DOF).map(|j| format!("j{j}")).collect();
    let settings = BridgeSettings::new("lwr", String::new(), names, limits, ClockMode::Lockstep);
    let Ok(mut bridge) = Bridge::new(settings) else { return };
    let from = SocketAddr::from(([127, 0, 0, 1], 49938));
    let mut link = Link::new(Some(from));
    let mut msr = MsrData::default();
    // The same bytes twice: a new packet, then its resend.
    for _ in 0..2 {
        let seq = match link.accept(data, from, &mut msr) {
            Packet::New(s) | Packet::Again(s) => s,
            Packet::Ignored => return,
        };
        bridge.on_msr(&msr, seq);
        let _ = bridge.reset_done();
        let mut state = RobotState::zeroed(DOF);
        bridge.state_into(&mut state);
        assert_eq!(state.q.len(), DOF);
        let mut dynamics = RobotDynamics::default();
        bridge.dynamics_into(&mut dynamics);
        assert_eq!(dynamics.mass_matrix.len(), DOF * DOF);
        let mut cmd = CmdData::default();
        bridge.fill_cmd(&mut cmd);
        let mut buf = [0u8; fri::CMD_SIZE];
        assert_eq!(cmd.encode(&mut buf).len(), fri::CMD_SIZE);
        let _ = bridge
            .on_mode(&ModeRequest { owner: Some("fuzz".into()), ..ModeRequest::mode(RobotMode::Impedance) });
    }
}
