//! The synthesis from the demonstrations' own segments ([`Synthesis::DemonstrationSegments`]): what the
//! data holds of a path, without the averaging of eq. 19.
//!
//! A node's mean torque averages every demonstration passing the node, so eq. 19 feeds forward the
//! neighbours' needs as well as the movement's own. But the database keeps, for every level, each
//! demonstration's visits in order (`Level::demonstration_path`: node and number of samples), so every
//! visit is a known range of that demonstration's samples; and the planner holds the samples themselves,
//! sampled from the stored CMPs exactly as the database sampled them for the build
//! (`motion_db::sampling::sample_cmp` at the build's Δ and κ), checked against the build
//! ([`DemonstrationSamples::new`]). With both, a path becomes:
//!
//! - a **cover** ([`DemonstrationSamples::cover`]): for each node of the path a visit of a demonstration
//!   to it, consecutive nodes by consecutive visits of one demonstration (a *stretch*), a new stretch
//!   beginning only inside a node that the previous stretch's demonstration also visits (a *switch*).
//!   Every edge of a path is a transition some demonstration made (eq. 18), so a cover always exists. The
//!   cover has the fewest switches (dynamic programming over the path), and among those the switches
//!   where the two demonstrations are nearest: the distance of the two visits' centre samples in the
//!   clustering state (the tree's own metric). A `start:` endpoint begins with the first visit of its
//!   demonstration, a `final:` one ends with the last visit of its.
//! - a **sequence** ([`DemonstrationSamples::sequence`]): each stretch's own samples (state, and learned
//!   torque at every κ, every Δ), and across each switch node a blend of the two visits: both mapped
//!   onto u ∈ [0, 1] over their own lengths r and r' (sample index a + u r), mixed with the weight
//!   w(u) = 3u² − 2u³, the lowest-degree polynomial from 0 to 1 with zero slope at both ends, so that the
//!   blended curve leaves one demonstration and joins the other with their own values and slopes (C¹).
//!   Its time runs at the mixed rate dt/du = Δ((1 − w) r + w r'), so the blend lasts Δ (r + r') / 2, the
//!   mean of the two visits; its velocity is the exact derivative of the blended positions. A path along
//!   one demonstration, from its start to its end, is that demonstration's samples, bit for bit.
//!
//! The blend is confined to the switch node because that is where the data says the two demonstrations
//! are one: the node holds both within the build's split threshold. Between samples (a blend's u grid
//! falls between them) a state is the cubic Hermite through the two neighbouring samples' positions and
//! velocities (the same interpolation `crate::synthesis` uses), a velocity and a torque linear.

use std::collections::HashMap;

use motion_db::{Demonstration, Level, MotionDatabase};
use protocol::msg::planner::SequencePoint;

/// A visit of a demonstration to a node of the path: its index in the demonstration's visit sequence on the
/// level, and its samples `first..first + samples`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Visit {
    pub demonstration: usize,
    pub visit: usize,
    pub first: usize,
    pub samples: usize,
}

impl Visit {
    fn centre(&self) -> usize {
        self.first + self.samples / 2
    }
}

/// A stretch of the path passed by one demonstration node after node: its visits `first` to `last`
/// (consecutive in the demonstration's visit sequence), at the path's nodes `at..=until`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Stretch {
    pub first: Visit,
    pub last: Visit,
    pub at: usize,
    pub until: usize,
}

impl Stretch {
    pub fn demonstration(&self) -> usize {
        self.first.demonstration
    }
}

/// An exact end of the sequence: the first or the last sample of a demonstration (a `start:` or `final:`
/// endpoint; a configuration has none).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Anchor {
    First(usize),
    Last(usize),
}

impl Anchor {
    pub fn demonstration(&self) -> usize {
        match *self {
            Anchor::First(j) | Anchor::Last(j) => j,
        }
    }
}

/// The cheapest partial cover leaving a node by a visit: its cost and, if it switched inside the node,
/// the visit it arrived by (indices into the node's visits).
type Settled = Option<(Cost, Option<usize>)>;

/// The cost of a partial cover: switches first, then the summed distance at the switches.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Cost {
    switches: u32,
    gap: f64,
}

impl Cost {
    const ZERO: Cost = Cost { switches: 0, gap: 0.0 };
    fn less(&self, other: &Cost) -> bool {
        self.switches.cmp(&other.switches).then(self.gap.total_cmp(&other.gap)).is_lt()
    }
}

/// Every demonstration of a build as the database sampled it (the order of `MotionDatabase::demonstrations`).
#[derive(Clone, Debug)]
pub struct DemonstrationSamples {
    dof: usize,
    /// Δ [s] between samples at κ = 1.
    interval: f64,
    velocity_scale: f64,
    /// Per demonstration, n × 2d (eq. 16 layout).
    states: Vec<Vec<f64>>,
    /// Per demonstration, per κ of the build (its order), n × d [N·m].
    torques: Vec<Vec<Vec<f64>>>,
}

/// Two means of the same samples, summed in a different order, agree to this relative tolerance: the
/// rounding of a mean of n values is below n·ε ≈ 2e-10 relative for the n ≤ 10⁶ samples of a build,
/// and a demonstration re-taught or re-learned since the build differs by orders of magnitude more.
const SAME_MEAN: f64 = 1e-9;

impl DemonstrationSamples {
    /// The samples of `demonstrations` (each the `sample_cmp` of a demonstration's CMP at the build's Δ and
    /// every κ of the build), or why they are not the samples `db` was built from: a demonstration
    /// missing, a different number of samples, a κ missing, or a node of the deepest level whose mean state
    /// or mean torque its samples do not reproduce (the CMP changed since the build).
    pub fn new(db: &MotionDatabase, demonstrations: Vec<Demonstration>) -> Result<Self, String> {
        let (d, dim) = (db.dof(), db.state_dimension());
        let kappas = db.time_scales();
        let mut by_name: HashMap<String, Demonstration> =
            demonstrations.into_iter().map(|x| (x.name.clone(), x)).collect();
        let (mut states, mut torques) = (Vec::new(), Vec::new());
        for info in db.demonstrations() {
            let demo = by_name
                .remove(&info.name)
                .ok_or_else(|| format!("{} is in the build but its samples were not given", info.name))?;
            let n = demo.phases.len();
            if n != info.samples || demo.states.len() != n * dim {
                return Err(format!(
                    "{} has {n} samples ({} state values), the build {} of {dim} values",
                    info.name,
                    demo.states.len(),
                    info.samples
                ));
            }
            let mut per_kappa = Vec::with_capacity(kappas.len());
            for &k in kappas {
                let t = demo
                    .torques
                    .iter()
                    .find(|t| (t.time_scale - k).abs() <= 1e-9 * k)
                    .filter(|t| t.torques.len() == n * d)
                    .ok_or_else(|| format!("{} has no torques at κ = {k} for its {n} samples", info.name))?;
                per_kappa.push(t.torques.clone());
            }
            states.push(demo.states);
            torques.push(per_kappa);
        }
        let samples = DemonstrationSamples {
            dof: d,
            interval: db.parameters().sampling_interval_s,
            velocity_scale: db.parameters().velocity_scale_s,
            states,
            torques,
        };
        samples.check_means(db)?;
        Ok(samples)
    }

    /// Every node of the deepest level (a partition of all samples) against the means of the samples its
    /// visits hold.
    fn check_means(&self, db: &MotionDatabase) -> Result<(), String> {
        let level = db.deepest_level();
        let (d, dim, nk) = (self.dof, 2 * self.dof, self.torques.first().map_or(0, Vec::len));
        let m = level.node_count();
        let (mut state, mut torque, mut count) = (vec![0.0; m * dim], vec![0.0; m * nk * d], vec![0usize; m]);
        for j in 0..self.states.len() {
            let mut i = 0;
            for visit in level.demonstration_path(j).map_err(|e| e.to_string())? {
                for s in i..i + visit.samples as usize {
                    count[visit.node] += 1;
                    for (acc, x) in
                        state[visit.node * dim..][..dim].iter_mut().zip(&self.states[j][s * dim..])
                    {
                        *acc += x;
                    }
                    for k in 0..nk {
                        let row = &self.torques[j][k][s * d..(s + 1) * d];
                        for (acc, x) in torque[(visit.node * nk + k) * d..][..d].iter_mut().zip(row) {
                            *acc += x;
                        }
                    }
                }
                i += visit.samples as usize;
            }
            if i != self.states[j].len() / dim {
                return Err(format!("demonstration {j}: its visits hold {i} samples"));
            }
        }
        let same = |a: f64, b: f64| (a - b).abs() <= SAME_MEAN * (1.0 + b.abs());
        for (index, node) in level.nodes().enumerate() {
            let n = count[index];
            if n != node.sample_count() {
                return Err(format!("node {}: {n} samples, the build {}", node.id().0, node.sample_count()));
            }
            let mean = node.mean_state();
            if let Some(c) = (0..dim).find(|&c| !same(state[index * dim + c] / n as f64, mean[c])) {
                return Err(format!(
                    "node {}: the samples' mean state [{c}] is {}, the build's {} (the CMPs changed since the build)",
                    node.id().0,
                    state[index * dim + c] / n as f64,
                    mean[c]
                ));
            }
            for k in 0..nk {
                let built = node.mean_torque_at(k);
                let sums = &torque[(index * nk + k) * d..][..d];
                if let Some(c) = (0..d).find(|&c| !same(sums[c] / n as f64, built[c])) {
                    return Err(format!(
                        "node {}: the samples' mean torque [{c}] at κ = {} is {}, the build's {} (the torques \
                         were learned again since the build)",
                        node.id().0,
                        db.time_scales()[k],
                        sums[c] / n as f64,
                        built[c]
                    ));
                }
            }
        }
        Ok(())
    }

    fn state(&self, j: usize, i: usize) -> &[f64] {
        &self.states[j][i * 2 * self.dof..(i + 1) * 2 * self.dof]
    }

    fn torque(&self, j: usize, k: usize, i: usize) -> &[f64] {
        &self.torques[j][k][i * self.dof..(i + 1) * self.dof]
    }

    fn sample_count(&self, j: usize) -> usize {
        self.states[j].len() / (2 * self.dof)
    }

    /// The state of demonstration `j` at the fractional sample index `x` (clamped to its samples: past its
    /// last sample a demonstration rests at its goal): cubic Hermite positions, linear velocities.
    fn state_at(&self, j: usize, x: f64) -> Vec<f64> {
        let n = self.sample_count(j);
        let x = x.clamp(0.0, (n - 1) as f64);
        let i = (x.floor() as usize).min(n.saturating_sub(2));
        let f = x - i as f64;
        if n < 2 || f == 0.0 {
            return self.state(j, i.min(n - 1)).to_vec();
        }
        let (a, b, h) = (self.state(j, i), self.state(j, i + 1), self.interval);
        let mut out = Vec::with_capacity(2 * self.dof);
        for c in 0..self.dof {
            let (p0, m0, p1, m1) = (a[2 * c], a[2 * c + 1], b[2 * c], b[2 * c + 1]);
            out.push(crate::synthesis::hermite(p0, m0, p1, m1, h, f * h));
            out.push(m0 + f * (m1 - m0));
        }
        out
    }

    /// The torques of demonstration `j` at the κ indices `kappas` at the fractional sample index `x`
    /// (clamped), linear between samples.
    fn torques_at(&self, j: usize, x: f64, kappas: &[usize]) -> Vec<Vec<f64>> {
        let n = self.sample_count(j);
        let x = x.clamp(0.0, (n - 1) as f64);
        let i = (x.floor() as usize).min(n.saturating_sub(2));
        let f = x - i as f64;
        kappas
            .iter()
            .map(|&k| {
                let a = self.torque(j, k, i);
                if n < 2 || f == 0.0 {
                    return self.torque(j, k, i.min(n - 1)).to_vec();
                }
                let b = self.torque(j, k, i + 1);
                a.iter().zip(b).map(|(p, q)| p + f * (q - p)).collect()
            })
            .collect()
    }

    /// Distance of the two visits' centre samples in the clustering state.
    fn gap(&self, a: &Visit, b: &Visit) -> f64 {
        let (x, y) = (self.state(a.demonstration, a.centre()), self.state(b.demonstration, b.centre()));
        let s = self.velocity_scale;
        x.iter()
            .zip(y)
            .enumerate()
            .map(|(c, (p, q))| {
                let e = if c % 2 == 1 { s * (p - q) } else { p - q };
                e * e
            })
            .sum::<f64>()
            .sqrt()
    }

    /// The cover of `path` (node indices of `level`) with the fewest switches, and among those the
    /// nearest switches (module documentation). `from` / `to`: the exact sample it must begin / end on
    /// (the visit holding it must begin / end the cover). `None` if there is no cover (a path whose
    /// consecutive nodes are not consecutive visits of any demonstration: not a path of the level's
    /// transition graph, or an anchor off the path's first or last node).
    pub fn cover(
        &self,
        level: &Level<'_>,
        path: &[usize],
        from: Option<Anchor>,
        to: Option<Anchor>,
    ) -> Option<Vec<Stretch>> {
        let position: HashMap<usize, usize> = path.iter().enumerate().map(|(i, &n)| (n, i)).collect();
        let mut visits: Vec<Vec<Visit>> = vec![Vec::new(); path.len()];
        let mut last_visit = vec![0usize; self.states.len()];
        for (j, last) in last_visit.iter_mut().enumerate() {
            let mut first = 0;
            for (v, visit) in level.demonstration_path(j).ok()?.enumerate() {
                let samples = visit.samples as usize;
                if let Some(&i) = position.get(&visit.node) {
                    visits[i].push(Visit { demonstration: j, visit: v, first, samples });
                }
                first += samples;
                *last = v;
            }
        }
        let anchored = |anchor: Option<Anchor>, c: &Visit| match anchor {
            None => true,
            Some(Anchor::First(j)) => c.demonstration == j && c.visit == 0,
            Some(Anchor::Last(j)) => c.demonstration == j && c.visit == last_visit[j],
        };
        // arrive[i][c]: the cheapest cover of path[..=i] whose stretch arrives at node i by visit c (and
        // the visit of node i − 1 it came from); settled[i][c]: the cheapest one leaving node i by visit c,
        // having arrived by it or switched to it from the visit it arrived by.
        let mut arrive: Vec<Vec<Option<(Cost, usize)>>> = Vec::with_capacity(path.len());
        let mut settled: Vec<Vec<Settled>> = Vec::with_capacity(path.len());
        for i in 0..path.len() {
            let here = &visits[i];
            let a: Vec<Option<(Cost, usize)>> = here
                .iter()
                .map(|c| {
                    if i == 0 {
                        return anchored(from, c).then_some((Cost::ZERO, usize::MAX));
                    }
                    let p = visits[i - 1]
                        .iter()
                        .position(|p| p.demonstration == c.demonstration && p.visit + 1 == c.visit)?;
                    settled[i - 1][p].map(|(cost, _)| (cost, p))
                })
                .collect();
            let s: Vec<Settled> = (0..here.len())
                .map(|c| {
                    let mut best = a[c].map(|(cost, _)| (cost, None));
                    for (o, arrival) in a.iter().enumerate() {
                        let Some((cost, _)) = arrival else { continue };
                        if o == c {
                            continue;
                        }
                        let switched = Cost {
                            switches: cost.switches + 1,
                            gap: cost.gap + self.gap(&here[o], &here[c]),
                        };
                        if best.is_none_or(|(b, _)| switched.less(&b)) {
                            best = Some((switched, Some(o)));
                        }
                    }
                    best
                })
                .collect();
            arrive.push(a);
            settled.push(s);
        }
        let last = path.len() - 1;
        let mut end: Option<(Cost, usize)> = None;
        for (c, visit) in visits[last].iter().enumerate() {
            if let (true, Some((cost, _))) = (anchored(to, visit), settled[last][c]) {
                if end.is_none_or(|(b, _)| cost.less(&b)) {
                    end = Some((cost, c));
                }
            }
        }
        // Back from the end: per node, the visit it is arrived by and the one it is left by.
        let mut steps = vec![(0usize, 0usize); path.len()];
        let mut c = end?.1;
        for i in (0..=last).rev() {
            let (_, switched) = settled[i][c]?;
            let arrival = switched.unwrap_or(c);
            steps[i] = (arrival, c);
            c = arrive[i][arrival]?.1;
        }
        let mut stretches = Vec::new();
        let (mut first, mut at) = (visits[0][steps[0].0], 0);
        for (i, &(arrival, leave)) in steps.iter().enumerate() {
            if arrival != leave {
                stretches.push(Stretch { first, last: visits[i][arrival], at, until: i });
                (first, at) = (visits[i][leave], i);
            }
        }
        stretches.push(Stretch { first, last: visits[last][steps[last].1], at, until: last });
        Some(stretches)
    }

    /// The sequence of `stretches` (module documentation), times at κ = `kappa`, torques at the build's κ
    /// indices `kappas`; and the time of each switch (the middle of its blend) at κ. `from` / `to`: the
    /// exact first / last sample (a `start:` or `final:` endpoint, the cover's anchors); without one (a
    /// configuration at rest, `from_state` / `to_state`) the sequence starts at the configuration half
    /// the first visit before that visit's centre sample, and ends at it half the last visit after the
    /// last visit's centre sample, as eq. 19 places its ends.
    #[allow(clippy::too_many_arguments)]
    pub fn sequence(
        &self,
        stretches: &[Stretch],
        from: Option<Anchor>,
        to: Option<Anchor>,
        from_state: &[f64],
        to_state: &[f64],
        kappas: &[usize],
        kappa: f64,
    ) -> (Vec<SequencePoint>, Vec<f64>) {
        let dt = self.interval;
        let anchor_sample = |anchor: Option<Anchor>, visit: &Visit| match anchor {
            Some(Anchor::First(_)) => 0,
            Some(Anchor::Last(j)) => self.sample_count(j) - 1,
            None => visit.centre(),
        };
        let mut points: Vec<SequencePoint> = Vec::new();
        let mut switch_times = Vec::new();
        let (mut last_time, mut next_time) = (0.0, 0.0);
        // The first sample of the stretch (the end of the blend into it, already in the sequence, for every
        // stretch but the first).
        let first = &stretches[0];
        let mut lo = anchor_sample(from, &first.first);
        if from.is_none() {
            let torques = self.torques_at(first.demonstration(), lo as f64, kappas);
            points.push(SequencePoint { state: from_state.to_vec(), torques, time_s: 0.0 });
            next_time = 0.5 * first.first.samples as f64 * dt;
        }
        for (k, s) in stretches.iter().enumerate() {
            let j = s.demonstration();
            let next = stretches.get(k + 1);
            // The stretch's last sample: the exact end, or where the blend out of it begins.
            let hi = match next {
                None => anchor_sample(to, &s.last),
                Some(_) => s.last.first.max(lo),
            };
            for i in (if k == 0 { lo } else { lo + 1 })..=hi {
                let torques = kappas.iter().map(|&m| self.torque(j, m, i).to_vec()).collect();
                points.push(SequencePoint { state: self.state(j, i).to_vec(), torques, time_s: next_time });
                last_time = next_time;
                next_time += dt;
            }
            let Some(next) = next else { break };
            // The blend: over the length of this stretch's visit of the switch node from sample `hi` (where
            // the visit begins, or the exact start inside it), and over the length of the next stretch's
            // visit up to where it ends (or up to the exact end inside it). Before its first sample and after
            // its last a demonstration rests at its ends (`state_at` clamps).
            let (a, b) = (s.last, next.first);
            let (ra, rb) = (a.samples as f64, b.samples as f64);
            let eb = if k + 2 == stretches.len() && next.first == next.last {
                anchor_sample(to, &b)
            } else {
                b.first + b.samples
            };
            let steps = (0.5 * (ra + rb)).round().max(1.0) as usize;
            // Time since the blend's start at u: Δ ∫ (1 − w) r_a + w r_b du, ∫₀ᵘ w = u³ − u⁴/2.
            let time = |u: f64| dt * (ra * u + (rb - ra) * (u * u * u - 0.5 * u * u * u * u));
            let t0 = last_time;
            for step in 1..=steps {
                let u = step as f64 / steps as f64;
                let (w, dw) = (u * u * (3.0 - 2.0 * u), 6.0 * u * (1.0 - u));
                let (xa, xb) = (hi as f64 + u * ra, eb as f64 - rb + u * rb);
                let (sa, sb) = (self.state_at(a.demonstration, xa), self.state_at(b.demonstration, xb));
                let rate = (1.0 - w) * ra + w * rb;
                let state = (0..self.dof)
                    .flat_map(|c| {
                        let (qa, va, qb, vb) = (sa[2 * c], sa[2 * c + 1], sb[2 * c], sb[2 * c + 1]);
                        let q = (1.0 - w) * qa + w * qb;
                        let v = ((1.0 - w) * ra * va + w * rb * vb + dw * (qb - qa) / dt) / rate;
                        [q, v]
                    })
                    .collect();
                let (ta, tb) = (
                    self.torques_at(a.demonstration, xa, kappas),
                    self.torques_at(b.demonstration, xb, kappas),
                );
                let torques = ta
                    .iter()
                    .zip(&tb)
                    .map(|(p, q)| p.iter().zip(q).map(|(x, y)| (1.0 - w) * x + w * y).collect())
                    .collect();
                points.push(SequencePoint { state, torques, time_s: t0 + time(u) });
            }
            switch_times.push((t0 + time(0.5)) * kappa);
            last_time = t0 + time(1.0);
            next_time = last_time + dt;
            lo = eb;
        }
        if to.is_none() {
            let s = stretches.last().expect("a cover has a stretch");
            let torques = points.last().map(|p| p.torques.clone()).unwrap_or_default();
            let time_s = last_time + 0.5 * s.last.samples as f64 * dt;
            points.push(SequencePoint { state: to_state.to_vec(), torques, time_s });
        }
        for p in &mut points {
            p.time_s *= kappa;
        }
        (points, switch_times)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const DT: f64 = 0.01;

    /// One joint moving at `speed` from `q0`, `n` samples, its torque 10 q + κ at each κ of `kappas`.
    fn line(q0: f64, speed: f64, n: usize, kappas: &[f64]) -> (Vec<f64>, Vec<Vec<f64>>) {
        let q = |i: usize| q0 + speed * i as f64 * DT;
        let states = (0..n).flat_map(|i| [q(i), speed]).collect();
        let torques = kappas.iter().map(|k| (0..n).map(|i| 10.0 * q(i) + k).collect()).collect();
        (states, torques)
    }

    fn visit(demonstration: usize, visit: usize, first: usize) -> Visit {
        Visit { demonstration, visit, first, samples: 100 }
    }

    /// Demonstration 0 at 1 rad/s and demonstration 1 at 1.05 rad/s, both 300 samples in three visits of
    /// 100; the path leaves 0 for 1 across their second visits (samples 100-199), where 1 runs from
    /// 0.005 rad below 0 to 0.045 rad above it.
    fn switching() -> (DemonstrationSamples, Vec<Stretch>) {
        let (a, ta) = line(0.0, 1.0, 300, &[1.0, 2.0]);
        let (b, tb) = line(-0.055, 1.05, 300, &[1.0, 2.0]);
        let samples = DemonstrationSamples {
            dof: 1,
            interval: DT,
            velocity_scale: 0.125,
            states: vec![a, b],
            torques: vec![ta, tb],
        };
        let stretches = vec![
            Stretch { first: visit(0, 0, 0), last: visit(0, 1, 100), at: 0, until: 1 },
            Stretch { first: visit(1, 1, 100), last: visit(1, 2, 200), at: 1, until: 2 },
        ];
        (samples, stretches)
    }

    #[test]
    fn a_switch_blends_the_two_visits_continuously_in_position_and_velocity() {
        let (s, stretches) = switching();
        let (from, to) = (Some(Anchor::First(0)), Some(Anchor::Last(1)));
        let kappa = 2.0;
        let (seq, switch_times) = s.sequence(&stretches, from, to, &[], &[], &[0, 1], kappa);
        // Demonstration 0 up to where its visit of the switch node begins (sample 100), a blend of
        // (100 + 100) / 2 points ending on demonstration 1's sample 200 (where its visit ends), then 1's
        // samples to its last.
        assert_eq!(seq.len(), 101 + 100 + 99);
        for (i, p) in seq.iter().enumerate().take(101) {
            assert_eq!(p.state, s.state(0, i), "sample {i} of demonstration 0");
            assert_eq!(p.torques, [s.torque(0, 0, i), s.torque(0, 1, i)]);
            assert!((p.time_s - kappa * i as f64 * DT).abs() < 1e-12);
        }
        for (i, p) in seq.iter().enumerate().skip(200) {
            assert_eq!(p.state, s.state(1, i), "sample {i} of demonstration 1");
            assert_eq!(p.torques, [s.torque(1, 0, i), s.torque(1, 1, i)]);
            assert!((p.time_s - kappa * i as f64 * DT).abs() < 1e-9, "{} at sample {i}", p.time_s);
        }
        // The switch at the middle of the blend: (100 + 50) Δ at κ.
        assert_eq!(switch_times.len(), 1);
        assert!((switch_times[0] - kappa * 1.5).abs() < 1e-12, "{switch_times:?}");
        // C¹: every step of the sequence moves as its end velocities say (trapezoid rule; velocities are at
        // κ = 1, times at κ): the velocity is the derivative of the blended positions, the offset between
        // the two visits absorbed by the weight's slope. The bound is the trapezoid rule's error h² q''' / 12
        // on the blend (q''' ≈ 12 × 0.045 rad/s³ from w''' and the offset), ~5e-6 rad/s at h = 10 ms.
        let mut worst: f64 = 0.0;
        for w in seq.windows(2) {
            let slope = kappa * (w[1].state[0] - w[0].state[0]) / (w[1].time_s - w[0].time_s);
            worst = worst.max((slope - 0.5 * (w[0].state[1] + w[1].state[1])).abs());
        }
        assert!(worst < 1e-4, "a step off its velocities by {worst} rad/s");
        // No kink where the blend leaves 0 and joins 1: the weight's slope is zero at both ends, so the
        // first and last steps of the blend change the velocity by ~dw(Δu) × offset / (Δ r) ≈ 3e-3 rad/s.
        assert!((seq[101].state[1] - seq[100].state[1]).abs() < 0.01, "{:?}", &seq[100..102]);
        assert!((seq[200].state[1] - seq[199].state[1]).abs() < 0.01, "{:?}", &seq[199..201]);
        // The torques mix as the states do: from 0's value (11 N·m) to 1's (21.45 N·m), increasing.
        let blend: Vec<f64> = seq[100..=200].iter().map(|p| p.torques[0][0]).collect();
        assert!(blend.windows(2).all(|w| w[1] > w[0]), "{blend:?}");
        assert!((blend[0] - 11.0).abs() < 1e-9 && (blend[100] - 21.45).abs() < 1e-9, "{blend:?}");
    }

    #[test]
    fn a_configuration_endpoint_is_placed_half_a_visit_from_its_centre_sample() {
        let (s, stretches) = switching();
        let (from_q, to_q) = ([0.3, 0.0], [3.0, 0.0]);
        let (seq, _) = s.sequence(&stretches, None, None, &from_q, &to_q, &[0], 1.0);
        assert_eq!(seq[0].state, from_q);
        assert_eq!(seq[0].time_s, 0.0);
        // The first visit's centre sample (50) half a visit (0.5 s) after the configuration.
        assert_eq!(seq[1].state, s.state(0, 50));
        assert!((seq[1].time_s - 0.5).abs() < 1e-12);
        // The last visit's centre sample (250), then the configuration half a visit later.
        let n = seq.len();
        assert_eq!(seq[n - 2].state, s.state(1, 250));
        assert_eq!(seq[n - 1].state, to_q);
        assert!((seq[n - 1].time_s - seq[n - 2].time_s - 0.5).abs() < 1e-9);
        assert!(seq.windows(2).all(|w| w[1].time_s > w[0].time_s));
    }
}
