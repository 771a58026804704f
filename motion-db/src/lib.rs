//! # motion-db — the hierarchical motion database of section III-A (Fig. 1)
//!
//! A pure library, used by the database service (which builds and persists it) and the planner (which
//! searches it): no I/O, no zenoh. From stored CMPs ([`sampling`]) to a binary tree of state vectors built by
//! recursive 2-means, a transition graph at every level, and per node and κ the mean feed-forward torque and
//! mean duration.
//!
//! # Structure
//! - Level 1 is the root, holding every sample (X of eq. 15). A node of level ℓ with d_k (eq. 17) ≥
//!   `split_threshold` and at least two distinct samples is split by 2-means ([`kmeans`]) into two nodes
//!   of level ℓ + 1; any other node *stops* and is extended unchanged to every deeper level, so that every
//!   sample is represented at every level. The same [`NodeId`] then appears on each of those levels.
//! - Each level has its own node numbering (`0..level.node_count()`, tree order), its transition graph
//!   (eq. 18, see [`transition_graph`] for how nodes holding final samples are normalised) and, for each
//!   demonstration, its sequence of visited nodes.
//! - A node stores its mean state, or the exact configuration when it holds exactly one start/final
//!   sample ([`Representative`]); n_k; d_k; and for each κ the mean feed-forward torque and the mean
//!   duration t_d.
//!
//! # Mean duration t_d
//! A *visit* is a maximal run of consecutive samples of one demonstration inside the node. At time scale κ
//! a visit of r samples lasts r·κ·Δ, and t_d is the mean over all visits: `t_d = κ·Δ·n_k / visits_k`. Eq. 19
//! places consecutive nodes of a path (t_d(k−1) + t_dk)/2 apart: for a demonstration that leaves node k−1
//! into node k, that is exactly the time from the middle of its stay in k−1 to the middle of its stay in k.
//!
//! # Nearest node
//! [`Level::nearest_node`] is exact (Euclidean, over the level's representatives): branch-and-bound over the
//! binary tree with ball and 2-means-slab bounds ([`nearest`]).

pub mod binary_tree;
pub mod build;
pub mod codec;
pub mod error;
#[doc(hidden)]
pub mod fuzzing;
pub mod kmeans;
pub mod library;
pub mod nearest;
pub mod sampling;
pub mod synthetic;
pub mod transition_graph;

pub use binary_tree::{Representative, StopReason};
pub use build::{BuildParameters, BuildProgress, BuildStatistics};
pub use error::{Error, Result};
pub use library::{Demonstration, MotionLibrary, TorqueTrajectory};

use binary_tree::{BinaryTree, NONE};
use transition_graph::TransitionGraph;

/// Identifies a node of the binary tree (the same id on every level the node appears on). The root is 0.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, serde::Serialize, serde::Deserialize)]
pub struct NodeId(pub u32);

/// A demonstration the database was built from.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct DemonstrationInfo {
    pub name: String,
    pub samples: usize,
}

/// The built motion database. Immutable; build with [`MotionDatabase::build`], persist with
/// [`MotionDatabase::to_bytes`] / [`MotionDatabase::from_bytes`].
#[derive(Debug, Clone, PartialEq)]
pub struct MotionDatabase {
    pub(crate) parameters: BuildParameters,
    pub(crate) dof: usize,
    pub(crate) time_scales: Vec<f64>,
    pub(crate) demonstrations: Vec<DemonstrationInfo>,
    pub(crate) tree: BinaryTree,
    pub(crate) levels: Vec<TransitionGraph>,
}

/// Answer of a nearest-node query.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NearestNode {
    /// Index of the node within the level.
    pub index: usize,
    pub node: NodeId,
    /// Euclidean distance from the query to the node's representative.
    pub distance: f64,
}

/// One edge of a level's transition graph.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Transition {
    /// Target node index within the level.
    pub to: usize,
    /// m_kl of eq. 18.
    pub count: u32,
    /// P_kl = m_kl / s_k (see [`transition_graph`]).
    pub probability: f64,
}

/// A stay of a demonstration in one node of a level: `samples` consecutive samples.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Visit {
    /// Node index within the level.
    pub node: usize,
    pub samples: u32,
}

impl MotionDatabase {
    /// Builds the database from a validated library (eqs. 15-18). Deterministic: the same library and
    /// parameters give a bit-identical database (and `to_bytes`).
    pub fn build(library: &MotionLibrary, parameters: &BuildParameters) -> Result<Self> {
        build::build(library, parameters, &mut |_| {})
    }

    /// As [`MotionDatabase::build`], calling `progress` after each level.
    pub fn build_with_progress(
        library: &MotionLibrary,
        parameters: &BuildParameters,
        progress: &mut dyn FnMut(BuildProgress),
    ) -> Result<Self> {
        build::build(library, parameters, progress)
    }

    pub fn parameters(&self) -> &BuildParameters {
        &self.parameters
    }

    /// Number of joints d.
    pub fn dof(&self) -> usize {
        self.dof
    }

    /// Length of a state vector, 2d.
    pub fn state_dimension(&self) -> usize {
        2 * self.dof
    }

    /// The learned time scales κ, ascending.
    pub fn time_scales(&self) -> &[f64] {
        &self.time_scales
    }

    /// Position of κ in [`MotionDatabase::time_scales`] (exact match, or within 1e-9 relative).
    pub fn time_scale_index(&self, kappa: f64) -> Result<usize> {
        self.time_scales
            .iter()
            .position(|&k| k == kappa || (k - kappa).abs() <= 1e-9 * k.abs().max(kappa.abs()))
            .ok_or_else(|| Error::UnknownTimeScale { kappa, known: self.time_scales.clone() })
    }

    pub fn demonstrations(&self) -> &[DemonstrationInfo] {
        &self.demonstrations
    }

    /// Index of a demonstration by name.
    pub fn demonstration_index(&self, name: &str) -> Result<usize> {
        self.demonstrations
            .iter()
            .position(|d| d.name == name)
            .ok_or_else(|| Error::UnknownDemonstration { name: name.to_owned() })
    }

    /// Total number of samples n.
    pub fn sample_count(&self) -> usize {
        self.tree.sample_count[0] as usize
    }

    /// Number of levels; level 1 is the root, level `level_count()` the deepest.
    pub fn level_count(&self) -> usize {
        self.levels.len()
    }

    /// Level `number` (1-based).
    pub fn level(&self, number: usize) -> Result<Level<'_>> {
        match number.checked_sub(1).and_then(|i| self.levels.get(i)) {
            Some(graph) => Ok(Level { db: self, graph }),
            None => Err(Error::LevelOutOfRange { level: number, levels: self.levels.len() }),
        }
    }

    /// The deepest (last) level, the finest representation.
    pub fn deepest_level(&self) -> Level<'_> {
        Level { db: self, graph: self.levels.last().expect("a database has at least the root level") }
    }

    /// All levels, root first.
    pub fn levels(&self) -> impl ExactSizeIterator<Item = Level<'_>> + '_ {
        self.levels.iter().map(move |graph| Level { db: self, graph })
    }

    /// Number of distinct tree nodes.
    pub fn node_count(&self) -> usize {
        self.tree.len()
    }

    /// A tree node by id.
    pub fn node(&self, id: NodeId) -> Result<Node<'_>> {
        if (id.0 as usize) < self.tree.len() {
            Ok(Node { db: self, id: id.0 })
        } else {
            Err(Error::NodeOutOfRange { node: id.0, nodes: self.tree.len() })
        }
    }

    /// The nearest node of level `level` to `state`; see [`Level::nearest_node`].
    pub fn nearest_node(&self, level: usize, state: &[f64]) -> Result<NearestNode> {
        self.level(level)?.nearest_node(state)
    }

    /// Figures about the build (node counts, k-means convergence, stop reasons).
    pub fn statistics(&self) -> BuildStatistics {
        let t = &self.tree;
        let count = |reason: StopReason| t.stop.iter().filter(|&&s| s == reason as u8).count();
        let split: Vec<usize> = (0..t.len()).filter(|&i| t.first_child[i] != NONE).collect();
        BuildStatistics {
            samples: self.sample_count(),
            levels: self.levels.len(),
            tree_nodes: t.len(),
            nodes_per_level: self.levels.iter().map(|g| g.nodes.len()).collect(),
            edges_per_level: self.levels.iter().map(|g| g.edge_targets.len()).collect(),
            splits: split.len(),
            unconverged_splits: split.iter().filter(|&&i| t.kmeans_converged[i] == 0).count(),
            max_kmeans_iterations_used: split.iter().map(|&i| t.kmeans_iterations[i]).max().unwrap_or(0),
            stopped_below_threshold: count(StopReason::BelowThreshold),
            stopped_indivisible: count(StopReason::Indivisible),
            stopped_at_level_limit: count(StopReason::LevelLimit),
        }
    }

    /// `state` (rad, rad/s as eq. 16) in the clustering state: every velocity times
    /// [`BuildParameters::velocity_scale_s`].
    pub fn clustering_state(&self, state: &[f64]) -> Vec<f64> {
        let mut x = state.to_vec();
        library::scale_velocities(&mut x, self.parameters.velocity_scale_s);
        x
    }

    /// The inverse of [`MotionDatabase::clustering_state`] (exact for the default s = 2⁻³ s).
    fn physical_state(&self, x: &[f64]) -> Vec<f64> {
        let s = self.parameters.velocity_scale_s;
        x.iter().enumerate().map(|(i, &v)| if i % 2 == 1 { v / s } else { v }).collect()
    }

    fn check_state(&self, state: &[f64]) -> Result<()> {
        if state.len() != self.state_dimension() {
            return Err(Error::StateDimension {
                expected: self.state_dimension(),
                found: state.len(),
                dof: self.dof,
            });
        }
        // Beyond MAX_QUERY_MAGNITUDE squared distances overflow to infinity and every bound of the search
        // becomes NaN; no joint angle or velocity comes near it.
        match state.iter().position(|v| !(v.is_finite() && v.abs() <= MAX_QUERY_MAGNITUDE)) {
            Some(index) => Err(Error::NonFiniteQuery { index, value: state[index] }),
            None => Ok(()),
        }
    }
}

/// The largest magnitude of a query state's entry (rad, rad/s): far beyond any arm, far below where
/// squared distances overflow.
pub const MAX_QUERY_MAGNITUDE: f64 = 1e6;

/// One level of the database: its nodes, transition graph and demonstration paths.
///
/// Methods taking a node `index` (`0..node_count()`) panic on an index out of range, like slice indexing.
#[derive(Debug, Clone, Copy)]
pub struct Level<'a> {
    db: &'a MotionDatabase,
    graph: &'a TransitionGraph,
}

impl<'a> Level<'a> {
    /// 1-based level number.
    pub fn number(&self) -> usize {
        self.graph.level as usize
    }

    pub fn node_count(&self) -> usize {
        self.graph.nodes.len()
    }

    /// Tree node id of node `index` of this level.
    pub fn node_id(&self, index: usize) -> NodeId {
        NodeId(self.graph.nodes[index])
    }

    /// Node `index` of this level.
    pub fn node(&self, index: usize) -> Node<'a> {
        Node { db: self.db, id: self.graph.nodes[index] }
    }

    /// The level's nodes in index order.
    pub fn nodes(&self) -> impl ExactSizeIterator<Item = Node<'a>> + 'a {
        let db = self.db;
        self.graph.nodes.iter().map(move |&id| Node { db, id })
    }

    /// Index on this level of a tree node, if it is on this level.
    pub fn index_of(&self, id: NodeId) -> Option<usize> {
        self.graph.local_index(id.0)
    }

    /// Outgoing transitions of node `index`, targets ascending, self-loop included (empty for a node holding
    /// only final samples). Probabilities sum to 1 over a non-empty list.
    pub fn transitions(&self, index: usize) -> impl ExactSizeIterator<Item = Transition> + 'a {
        let g = self.graph;
        let range = g.edge_offsets[index] as usize..g.edge_offsets[index + 1] as usize;
        let total = f64::from(g.successor_counts[index]);
        range.map(move |e| Transition {
            to: g.edge_targets[e] as usize,
            count: g.edge_counts[e],
            probability: f64::from(g.edge_counts[e]) / total,
        })
    }

    /// s_k: samples of node `index` that have a successor (n_k minus its final samples).
    pub fn successor_count(&self, index: usize) -> u32 {
        self.graph.successor_counts[index]
    }

    /// Number of edges (self-loops included).
    pub fn edge_count(&self) -> usize {
        self.graph.edge_targets.len()
    }

    fn path_range(&self, demonstration: usize) -> Result<std::ops::Range<usize>> {
        let count = self.db.demonstrations.len();
        if demonstration >= count {
            return Err(Error::DemonstrationOutOfRange { index: demonstration, count });
        }
        let o = &self.graph.path_offsets;
        Ok(o[demonstration] as usize..o[demonstration + 1] as usize)
    }

    /// The nodes demonstration `demonstration` passes through on this level, in order, as visits.
    pub fn demonstration_path(
        &self,
        demonstration: usize,
    ) -> Result<impl ExactSizeIterator<Item = Visit> + 'a> {
        let g = self.graph;
        Ok(self
            .path_range(demonstration)?
            .map(move |p| Visit { node: g.path_nodes[p] as usize, samples: g.path_samples[p] }))
    }

    /// Node index of the demonstration's first sample.
    pub fn start_node(&self, demonstration: usize) -> Result<usize> {
        let range = self.path_range(demonstration)?;
        Ok(self.graph.path_nodes[range.start] as usize)
    }

    /// Node index of the demonstration's last sample.
    pub fn final_node(&self, demonstration: usize) -> Result<usize> {
        let range = self.path_range(demonstration)?;
        Ok(self.graph.path_nodes[range.end - 1] as usize)
    }

    /// The node whose representative is nearest (Euclidean, in the clustering state of
    /// [`BuildParameters::velocity_scale_s`]) to `state` (rad, rad/s; length 2d, interleaved as eq. 16).
    /// Exact; ties go to the smaller node id. About a microsecond on a level of a few thousand nodes.
    pub fn nearest_node(&self, state: &[f64]) -> Result<NearestNode> {
        self.db.check_state(state)?;
        let query = self.db.clustering_state(state);
        let (id, distance) = nearest::nearest(&self.db.tree, self.graph.level, &query);
        let index = self.graph.local_index(id).ok_or_else(|| self.no_node_at_a_finite_distance())?;
        Ok(NearestNode { index, node: NodeId(id), distance })
    }

    /// The same answer as [`Level::nearest_node`] by checking every node (reference for tests).
    pub fn nearest_node_brute_force(&self, state: &[f64]) -> Result<NearestNode> {
        self.db.check_state(state)?;
        let query = self.db.clustering_state(state);
        let (id, distance) = nearest::nearest_brute_force(&self.db.tree, &self.graph.nodes, &query);
        let index = self.graph.local_index(id).ok_or_else(|| self.no_node_at_a_finite_distance())?;
        Ok(NearestNode { index, node: NodeId(id), distance })
    }

    /// A bounded query ([`MAX_QUERY_MAGNITUDE`]) is at a finite distance from every node a build makes; a
    /// decoded database whose representatives or bounds are NaN or huge leaves the search no node at all.
    fn no_node_at_a_finite_distance(&self) -> Error {
        Error::CorruptMotionDatabase {
            detail: format!(
                "level {}: no node at a finite distance from the state (NaN or huge values in the tree)",
                self.graph.level
            ),
        }
    }
}

/// One tree node.
#[derive(Debug, Clone, Copy)]
pub struct Node<'a> {
    db: &'a MotionDatabase,
    id: u32,
}

impl<'a> Node<'a> {
    fn i(&self) -> usize {
        self.id as usize
    }

    pub fn id(&self) -> NodeId {
        NodeId(self.id)
    }

    /// The level on which the node first appears (it also appears on every deeper level if it stopped).
    pub fn first_level(&self) -> usize {
        self.db.tree.level[self.i()] as usize
    }

    /// The deepest level the node appears on.
    pub fn last_level(&self) -> usize {
        if self.children().is_some() {
            self.first_level()
        } else {
            self.db.levels.len()
        }
    }

    pub fn parent(&self) -> Option<NodeId> {
        let p = self.db.tree.parent[self.i()];
        (p != NONE).then_some(NodeId(p))
    }

    /// The two 2-means children (first: the cluster of the sample farthest from this node's mean), or `None`
    /// if the node stopped splitting.
    pub fn children(&self) -> Option<[NodeId; 2]> {
        let c = self.db.tree.first_child[self.i()];
        (c != NONE).then(|| [NodeId(c), NodeId(c + 1)])
    }

    /// Why the node stopped, `None` if it was split.
    pub fn stop_reason(&self) -> Option<StopReason> {
        StopReason::from_u8(self.db.tree.stop[self.i()]).flatten()
    }

    /// Lloyd iterations of the node's split (0 if not split) and whether they converged.
    pub fn kmeans_iterations(&self) -> (u32, bool) {
        (self.db.tree.kmeans_iterations[self.i()], self.db.tree.kmeans_converged[self.i()] == 1)
    }

    /// n_k.
    pub fn sample_count(&self) -> usize {
        self.db.tree.sample_count[self.i()] as usize
    }

    /// Number of visits (maximal runs of consecutive samples of one demonstration in the node).
    pub fn visit_count(&self) -> usize {
        self.db.tree.visit_count[self.i()] as usize
    }

    /// d_k of eq. 17, in the clustering state ([`BuildParameters::velocity_scale_s`]).
    pub fn mean_distance(&self) -> f64 {
        self.db.tree.mean_distance[self.i()]
    }

    /// Largest distance of a sample to the node mean, in the clustering state.
    pub fn bounding_radius(&self) -> f64 {
        self.db.tree.bounding_radius[self.i()]
    }

    /// The centroid (mean of the node's state vectors; rad, rad/s as eq. 16).
    pub fn mean_state(&self) -> Vec<f64> {
        self.db.physical_state(self.db.tree.mean_state(self.id))
    }

    /// The state the node stands for (rad, rad/s as eq. 16): the exact start/final configuration if it holds
    /// exactly one, else the mean (`representative_kind` says which).
    pub fn representative(&self) -> Vec<f64> {
        self.db.physical_state(self.db.tree.representative(self.id))
    }

    pub fn representative_kind(&self) -> Representative {
        let t = &self.db.tree;
        Representative::decode(t.representative_kind[self.i()], t.representative_demonstration[self.i()])
            .expect("validated at build/decode")
    }

    /// Mean phase x of the node's samples.
    pub fn mean_phase(&self) -> f64 {
        self.db.tree.mean_phase[self.i()]
    }

    /// Indices (into `MotionDatabase::demonstrations`) of the demonstrations visiting the node, ascending.
    pub fn demonstrations(&self) -> &'a [u32] {
        let t = &self.db.tree;
        &t.demonstration_ids
            [t.demonstration_offsets[self.i()] as usize..t.demonstration_offsets[self.i() + 1] as usize]
    }

    /// Mean feed-forward torque (N·m, d values) over the node's samples at time scale κ.
    pub fn mean_torque(&self, kappa: f64) -> Result<&'a [f64]> {
        let k = self.db.time_scale_index(kappa)?;
        Ok(self.mean_torque_at(k))
    }

    /// Mean feed-forward torque at `time_scales()[index]`.
    pub fn mean_torque_at(&self, index: usize) -> &'a [f64] {
        let t = &self.db.tree;
        let start = (self.i() * t.time_scale_count + index) * t.dof;
        &t.mean_torque[start..start + t.dof]
    }

    /// Mean duration t_d (seconds) of a visit at time scale κ: κ·Δ·n_k / visits.
    pub fn mean_duration_s(&self, kappa: f64) -> Result<f64> {
        let k = self.db.time_scale_index(kappa)?;
        Ok(self.mean_duration_s_at(k))
    }

    /// Mean duration at `time_scales()[index]`.
    pub fn mean_duration_s_at(&self, index: usize) -> f64 {
        let t = &self.db.tree;
        t.mean_duration[self.i() * t.time_scale_count + index]
    }
}
