//! Building the motion database: the binary tree level by level (eqs. 15-17) and a transition graph per
//! level (eq. 18).

use serde::{Deserialize, Serialize};

use super::binary_tree::{BinaryTree, SampleIndex, StopReason, NONE};
use super::kmeans::{self, Scratch};
use super::library::MotionLibrary;
use super::transition_graph::TransitionGraph;
use super::{DemonstrationInfo, MotionDatabase};
use crate::error::{Error, Result};

/// Parameters of a build. All fields have defaults (`BuildParameters::default()`, and missing JSON fields).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct BuildParameters {
    /// Δ, seconds between consecutive state samples at κ = 1; a sample lasts κ·Δ at time scale κ.
    pub sampling_interval_s: f64,
    /// A node stops splitting when its d_k (eq. 17, mean Euclidean distance to its centroid in the
    /// clustering state, see `velocity_scale_s`) is below this. Default 0.05: a deepest-level node then
    /// spans roughly 4·d_k ≈ 0.2 of state-space arc length, and demonstrations passing within a few
    /// hundredths of each other share nodes, which is what connects them.
    pub split_threshold: f64,
    /// s, the weight of the velocities in the clustering state: every distance of the tree (k-means, d_k,
    /// the nearest node) is taken on `[q1, s q̇1, …, qd, s q̇d]`, so a velocity difference Δq̇ counts as the
    /// position difference Δq̇·s it makes in s seconds. Eq. 16 as printed is s = 1 s.
    ///
    /// The velocities are in the state to keep apart the same positions passed in different directions,
    /// not to keep apart movements that cross. Measured on the default scenario's two demonstrations where
    /// their positions come closest (0.014 rad apart, at 0.86-0.91 rad/s): their velocities differ by 0.28
    /// rad/s, so with s = 1 s they are 0.28 apart, 5.6x the split threshold; they never share a
    /// deepest-level node and the planner finds no path between them. The same stretch passed the other way
    /// differs by ≈ 1.8 rad/s. Between the two, s must be below 0.05 / 0.28 ≈ 0.18 s for that crossing to
    /// share nodes, and above 0.05 / 1.8 ≈ 0.03 s for opposite passes to stay apart. Default 0.125 s
    /// (2⁻³ s, so that scaling and unscaling a velocity is exact): crossing 0.037, opposite passes 0.22,
    /// and half the time a deepest-level node spans at a reach's 0.5-1 rad/s (0.2 rad in 0.2-0.4 s): the
    /// drift Δq̇·s of two movements within one node. `docs/protocol.md` (the motion database) has the figures.
    pub velocity_scale_s: f64,
    /// Cap on Lloyd iterations per 2-means split (the last assignment is kept when it is reached; the
    /// build statistics count such splits). Default 100; typical splits converge in 5-30.
    pub max_kmeans_iterations: u32,
    /// Cap on the number of levels (root = 1). Nodes still above the threshold there stop with
    /// `StopReason::LevelLimit`. Default 64; at most 1000.
    pub max_levels: u32,
}

impl Default for BuildParameters {
    fn default() -> Self {
        BuildParameters {
            sampling_interval_s: 0.01,
            split_threshold: 0.05,
            velocity_scale_s: 0.125,
            max_kmeans_iterations: 100,
            max_levels: 64,
        }
    }
}

impl BuildParameters {
    /// Checks every field, naming the first bad one.
    pub fn validate(&self) -> Result<()> {
        if !(1e-4..=1.0).contains(&self.sampling_interval_s) {
            return Err(Error::InvalidParameter {
                name: "sampling_interval_s",
                value: self.sampling_interval_s.to_string(),
                expected: "an interval in [1e-4, 1] s (e.g. 0.01)",
            });
        }
        if !(0.0..=100.0).contains(&self.split_threshold) {
            return Err(Error::InvalidParameter {
                name: "split_threshold",
                value: self.split_threshold.to_string(),
                expected: "a distance in [0, 100] (e.g. 0.05)",
            });
        }
        if !(1e-3..=10.0).contains(&self.velocity_scale_s) {
            return Err(Error::InvalidParameter {
                name: "velocity_scale_s",
                value: self.velocity_scale_s.to_string(),
                expected: "a time in [0.001, 10] s (e.g. 0.125; 1 is eq. 16 as printed)",
            });
        }
        if !(1..=10_000).contains(&self.max_kmeans_iterations) {
            return Err(Error::InvalidParameter {
                name: "max_kmeans_iterations",
                value: self.max_kmeans_iterations.to_string(),
                expected: "1..=10000 (e.g. 100)",
            });
        }
        if !(1..=1000).contains(&self.max_levels) {
            return Err(Error::InvalidParameter {
                name: "max_levels",
                value: self.max_levels.to_string(),
                expected: "1..=1000 (e.g. 64)",
            });
        }
        Ok(())
    }
}

/// Reported after each level is built.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BuildProgress {
    /// The level just completed (1 = root).
    pub level: usize,
    /// Nodes on that level.
    pub nodes: usize,
    /// Distinct tree nodes so far.
    pub tree_nodes: usize,
}

/// Figures about a finished build.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct BuildStatistics {
    pub samples: usize,
    pub levels: usize,
    /// Distinct tree nodes (stopped nodes extended downwards count once).
    pub tree_nodes: usize,
    pub nodes_per_level: Vec<usize>,
    pub edges_per_level: Vec<usize>,
    pub splits: usize,
    /// Splits whose 2-means hit `max_kmeans_iterations` before converging.
    pub unconverged_splits: usize,
    pub max_kmeans_iterations_used: u32,
    pub stopped_below_threshold: usize,
    pub stopped_indivisible: usize,
    pub stopped_at_level_limit: usize,
}

pub(crate) fn build(
    library: &MotionLibrary,
    parameters: &BuildParameters,
    progress: &mut dyn FnMut(BuildProgress),
) -> Result<MotionDatabase> {
    parameters.validate()?;
    let n = library.sample_count();
    if n == 0 {
        return Err(Error::EmptyLibrary);
    }
    if n >= u32::MAX as usize {
        return Err(Error::InvalidParameter {
            name: "sample count",
            value: n.to_string(),
            expected: "fewer than 2^32 − 1 samples",
        });
    }
    // The tree lives in the clustering state (velocities weighted by s); `Node` gives states back in rad
    // and rad/s. Only the states are copied (phases and torques are read from the library).
    let states = library.clustering_states(parameters.velocity_scale_s);
    let dim = library.state_dimension();
    let delta = parameters.sampling_interval_s;
    let samples = SampleIndex::new(library, &states);
    let mut tree = BinaryTree::new(library.dof, library.time_scales.len());
    let mut order: Vec<u32> = (0..n as u32).collect();
    tree.push_node(&samples, &order, 1, NONE, [f64::NEG_INFINITY, f64::INFINITY], delta);

    let mut current: Vec<(u32, std::ops::Range<usize>)> = vec![(0, 0..n)];
    let mut levels = Vec::new();
    let mut scratch = Scratch::default();
    let mut sample_local = Vec::new();
    let mut pairs = Vec::new();
    let mut level = 1u32;
    loop {
        levels.push(TransitionGraph::build(
            level,
            &current,
            &order,
            &library.offsets,
            &mut sample_local,
            &mut pairs,
        ));
        progress(BuildProgress { level: level as usize, nodes: current.len(), tree_nodes: tree.len() });

        let mut next = Vec::with_capacity(current.len() * 2);
        let mut any_split = false;
        for (id, range) in current {
            let node = id as usize;
            if tree.level[node] < level {
                // Stopped on an earlier level: extended unchanged.
                next.push((id, range));
                continue;
            }
            if tree.mean_distance[node] < parameters.split_threshold {
                tree.stop[node] = StopReason::BelowThreshold as u8;
                next.push((id, range));
                continue;
            }
            if level == parameters.max_levels {
                tree.stop[node] = StopReason::LevelLimit as u8;
                next.push((id, range));
                continue;
            }
            let mean = tree.mean_state(id).to_vec();
            let indices = &mut order[range.clone()];
            let Some(split) = kmeans::two_means(
                &states,
                dim,
                indices,
                &mean,
                parameters.max_kmeans_iterations,
                &mut scratch,
            ) else {
                tree.stop[node] = StopReason::Indivisible as u8;
                next.push((id, range));
                continue;
            };
            any_split = true;
            let middle = range.start + split.left_count;
            let a =
                tree.push_node(&samples, &order[range.start..middle], level + 1, id, split.ranges[0], delta);
            let b =
                tree.push_node(&samples, &order[middle..range.end], level + 1, id, split.ranges[1], delta);
            debug_assert_eq!(b, a + 1);
            tree.first_child[node] = a;
            tree.kmeans_iterations[node] = split.iterations;
            tree.kmeans_converged[node] = u8::from(split.converged);
            tree.split_normal_mut(id).copy_from_slice(&split.normal);
            next.push((a, range.start..middle));
            next.push((b, middle..range.end));
        }
        if !any_split {
            break;
        }
        current = next;
        level += 1;
    }

    let demonstrations = library
        .names
        .iter()
        .enumerate()
        .map(|(j, name)| DemonstrationInfo { name: name.clone(), samples: library.rows(j).len() })
        .collect();
    Ok(MotionDatabase {
        parameters: parameters.clone(),
        dof: library.dof,
        time_scales: library.time_scales.clone(),
        demonstrations,
        tree,
        levels,
    })
}
