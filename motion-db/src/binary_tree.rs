//! The binary tree of the motion database (section III-A, Fig. 1 left): nodes of state vectors split by
//! 2-means, with the per-node data the paper stores (mean state or exact start/final configuration, n_k,
//! d_k of eq. 17) and the right-hand side of Fig. 1 (per κ: mean feed-forward torque and mean duration).
//!
//! Storage is struct-of-arrays over node ids (`NodeId(0)` = the root): one contiguous `Vec<f64>` per
//! vector-valued field, so the whole tree is a handful of allocations and serializes as raw arrays.

use super::library::MotionLibrary;

/// Sentinel for "no node".
pub(crate) const NONE: u32 = u32::MAX;

/// Why a node was not split further.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[repr(u8)]
pub enum StopReason {
    /// d_k (eq. 17) is below `BuildParameters::split_threshold`.
    BelowThreshold = 1,
    /// The node holds fewer than two distinct state vectors (or 2-means could not separate them
    /// numerically, i.e. they differ by less than ~1e-8 of their magnitude).
    Indivisible = 2,
    /// The tree reached `BuildParameters::max_levels`; d_k was still ≥ the threshold.
    LevelLimit = 3,
}

impl StopReason {
    pub(crate) fn from_u8(v: u8) -> Option<Option<StopReason>> {
        match v {
            0 => Some(None),
            1 => Some(Some(StopReason::BelowThreshold)),
            2 => Some(Some(StopReason::Indivisible)),
            3 => Some(Some(StopReason::LevelLimit)),
            _ => None,
        }
    }
}

/// What a node stores as its state (the paper: "If the node contains exactly one start/final
/// configuration, we store it instead of the mean").
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Representative {
    /// The mean of the node's state vectors (the node holds zero or several start/final samples).
    Mean,
    /// The exact first sample of this demonstration (index into `MotionDatabase::demonstrations`).
    Start { demonstration: u32 },
    /// The exact last sample of this demonstration.
    Final { demonstration: u32 },
    /// The only sample of a one-sample demonstration: both its start and final configuration.
    StartAndFinal { demonstration: u32 },
}

impl Representative {
    pub(crate) fn encode(self) -> (u8, u32) {
        match self {
            Representative::Mean => (0, NONE),
            Representative::Start { demonstration } => (1, demonstration),
            Representative::Final { demonstration } => (2, demonstration),
            Representative::StartAndFinal { demonstration } => (3, demonstration),
        }
    }

    pub(crate) fn decode(kind: u8, demonstration: u32) -> Option<Representative> {
        Some(match kind {
            0 => Representative::Mean,
            1 => Representative::Start { demonstration },
            2 => Representative::Final { demonstration },
            3 => Representative::StartAndFinal { demonstration },
            _ => return None,
        })
    }
}

/// Struct-of-arrays storage of all tree nodes. Node `i`'s vectors are `mean_state[i*dim..(i+1)*dim]` etc.
#[derive(Debug, Clone, PartialEq, Default)]
pub(crate) struct BinaryTree {
    /// State dimension 2d.
    pub dim: usize,
    pub dof: usize,
    pub time_scale_count: usize,
    /// Level (1 = root) at which the node first appears.
    pub level: Vec<u32>,
    pub parent: Vec<u32>,
    /// Children are `first_child` and `first_child + 1`; `NONE` if not split.
    pub first_child: Vec<u32>,
    /// 0 = split, else `StopReason as u8`.
    pub stop: Vec<u8>,
    pub kmeans_iterations: Vec<u32>,
    /// 1 if the node's 2-means converged (or the node was not split), 0 if it hit the iteration cap.
    pub kmeans_converged: Vec<u8>,
    pub sample_count: Vec<u32>,
    /// Visits: maximal runs of consecutive samples of one demonstration inside the node.
    pub visit_count: Vec<u32>,
    /// d_k of eq. 17.
    pub mean_distance: Vec<f64>,
    /// max_i |x_ki − c_k|: every sample (hence every descendant's representative) lies in this ball.
    pub bounding_radius: Vec<f64>,
    pub mean_phase: Vec<f64>,
    pub mean_state: Vec<f64>,
    pub representative: Vec<f64>,
    pub representative_kind: Vec<u8>,
    pub representative_demonstration: Vec<u32>,
    /// Unit normal of the node's 2-means split (zeros if not split), `dim` per node.
    pub split_normal: Vec<f64>,
    /// Range `[lo, hi]` of the node's samples projected on its parent's `split_normal` (±∞ for the root).
    pub slab: Vec<f64>,
    /// Mean feed-forward torque, `time_scale_count × dof` per node (κ-major).
    pub mean_torque: Vec<f64>,
    /// Mean duration t_d in seconds, `time_scale_count` per node.
    pub mean_duration: Vec<f64>,
    /// Demonstrations visiting the node: `demonstration_ids[demonstration_offsets[i]..demonstration_offsets[i+1]]`.
    pub demonstration_offsets: Vec<u32>,
    pub demonstration_ids: Vec<u32>,
}

/// Per-sample facts the node statistics need, computed once per build.
pub(crate) struct SampleIndex<'a> {
    pub library: &'a MotionLibrary,
    /// The library's states in the clustering state (`MotionLibrary::clustering_states`), n × 2d.
    pub states: &'a [f64],
    /// Demonstration of each sample.
    pub demonstration: Vec<u32>,
}

impl<'a> SampleIndex<'a> {
    pub fn new(library: &'a MotionLibrary, states: &'a [f64]) -> Self {
        let mut demonstration = Vec::with_capacity(library.sample_count());
        for j in 0..library.demonstration_count() {
            demonstration.extend(std::iter::repeat_n(j as u32, library.rows(j).len()));
        }
        SampleIndex { library, states, demonstration }
    }

    fn is_start(&self, i: u32) -> bool {
        let j = self.demonstration[i as usize] as usize;
        self.library.offsets[j] == i as usize
    }

    fn is_final(&self, i: u32) -> bool {
        let j = self.demonstration[i as usize] as usize;
        self.library.offsets[j + 1] == i as usize + 1
    }
}

impl BinaryTree {
    pub fn new(dof: usize, time_scale_count: usize) -> Self {
        BinaryTree {
            dim: 2 * dof,
            dof,
            time_scale_count,
            demonstration_offsets: vec![0],
            ..Default::default()
        }
    }

    pub fn len(&self) -> usize {
        self.level.len()
    }

    /// Appends a node holding the samples `indices` (ascending) and computes everything it stores.
    /// `sampling_interval_s` is Δ; the node's duration at κ is κ·Δ·n_k / visits (see `mean_duration`).
    pub fn push_node(
        &mut self,
        samples: &SampleIndex<'_>,
        indices: &[u32],
        level: u32,
        parent: u32,
        slab: [f64; 2],
        sampling_interval_s: f64,
    ) -> u32 {
        let id = self.len() as u32;
        let library = samples.library;
        let dim = self.dim;
        let dof = self.dof;
        let x = samples.states;
        let n = indices.len();
        let inv_n = 1.0 / n as f64;

        // Mean state and phase (summed in ascending sample order: deterministic).
        let start = self.mean_state.len();
        self.mean_state.resize(start + dim, 0.0);
        let mut phase_sum = 0.0;
        {
            let mean = &mut self.mean_state[start..];
            for &i in indices {
                let r = &x[i as usize * dim..(i as usize + 1) * dim];
                for (m, v) in mean.iter_mut().zip(r) {
                    *m += v;
                }
                phase_sum += library.phases[i as usize];
            }
            mean.iter_mut().for_each(|m| *m *= inv_n);
        }
        let mean = &self.mean_state[start..];

        // d_k (eq. 17) and the bounding radius.
        let mut distance_sum = 0.0;
        let mut radius: f64 = 0.0;
        for &i in indices {
            let r = &x[i as usize * dim..(i as usize + 1) * dim];
            let d = super::kmeans::squared_distance(r, mean).sqrt();
            distance_sum += d;
            radius = radius.max(d);
        }

        // Visits, endpoints and visiting demonstrations from the (ascending) sample indices.
        let mut visits = 0u32;
        let mut endpoint: Option<(u32, Representative)> = None;
        let mut endpoints = 0usize;
        let mut previous: Option<u32> = None;
        for &i in indices {
            let j = samples.demonstration[i as usize];
            let continues = previous.is_some_and(|p| p + 1 == i && samples.demonstration[p as usize] == j);
            if !continues {
                visits += 1;
            }
            if previous.is_none_or(|p| samples.demonstration[p as usize] != j) {
                self.demonstration_ids.push(j);
            }
            let (s, f) = (samples.is_start(i), samples.is_final(i));
            if s || f {
                endpoints += 1;
                let kind = match (s, f) {
                    (true, true) => Representative::StartAndFinal { demonstration: j },
                    (true, false) => Representative::Start { demonstration: j },
                    _ => Representative::Final { demonstration: j },
                };
                endpoint = Some((i, kind));
            }
            previous = Some(i);
        }
        self.demonstration_offsets.push(self.demonstration_ids.len() as u32);

        let (kind, rep_demo) = match (endpoints, endpoint) {
            (1, Some((i, kind))) => {
                let r = &x[i as usize * dim..(i as usize + 1) * dim];
                self.representative.extend_from_slice(r);
                kind.encode()
            }
            _ => {
                self.representative.extend_from_slice(&self.mean_state[start..start + dim]);
                Representative::Mean.encode()
            }
        };

        // Per κ: mean torque and mean duration.
        for (k, &kappa) in library.time_scales.iter().enumerate() {
            let torques = &library.torques[k];
            let t0 = self.mean_torque.len();
            self.mean_torque.resize(t0 + dof, 0.0);
            let acc = &mut self.mean_torque[t0..];
            for &i in indices {
                let r = &torques[i as usize * dof..(i as usize + 1) * dof];
                for (a, v) in acc.iter_mut().zip(r) {
                    *a += v;
                }
            }
            acc.iter_mut().for_each(|a| *a *= inv_n);
            self.mean_duration.push(kappa * sampling_interval_s * n as f64 / visits as f64);
        }

        self.level.push(level);
        self.parent.push(parent);
        self.first_child.push(NONE);
        self.stop.push(0);
        self.kmeans_iterations.push(0);
        self.kmeans_converged.push(1);
        self.sample_count.push(n as u32);
        self.visit_count.push(visits);
        self.mean_distance.push(distance_sum * inv_n);
        self.bounding_radius.push(radius);
        self.mean_phase.push(phase_sum * inv_n);
        self.representative_kind.push(kind);
        self.representative_demonstration.push(rep_demo);
        self.split_normal.resize(self.split_normal.len() + dim, 0.0);
        self.slab.extend_from_slice(&slab);
        id
    }

    pub fn mean_state(&self, id: u32) -> &[f64] {
        &self.mean_state[id as usize * self.dim..(id as usize + 1) * self.dim]
    }

    pub fn representative(&self, id: u32) -> &[f64] {
        &self.representative[id as usize * self.dim..(id as usize + 1) * self.dim]
    }

    pub fn split_normal(&self, id: u32) -> &[f64] {
        &self.split_normal[id as usize * self.dim..(id as usize + 1) * self.dim]
    }

    pub fn split_normal_mut(&mut self, id: u32) -> &mut [f64] {
        &mut self.split_normal[id as usize * self.dim..(id as usize + 1) * self.dim]
    }

    pub fn slab(&self, id: u32) -> [f64; 2] {
        [self.slab[2 * id as usize], self.slab[2 * id as usize + 1]]
    }

    /// Whether node `id` is one of the nodes of level `level` (its own level, or a deeper one when it
    /// stopped splitting and was extended downwards).
    #[inline]
    pub fn is_at_level(&self, id: u32, level: u32) -> bool {
        let own = self.level[id as usize];
        own <= level && (own == level || self.first_child[id as usize] == NONE)
    }
}
