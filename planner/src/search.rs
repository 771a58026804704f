//! Shortest path in one level's transition graph with edge cost −log P_kl (eq. 18), i.e. the most probable
//! node sequence from a start node to a goal node (paper section III-B).
//!
//! A* needs an admissible heuristic; the only one available without geometry is a lower bound on the
//! remaining −log P, which is 0 for all that the graph tells us (a single transition can have P = 1).
//! A* with h = 0 is Dijkstra, so this is plain Dijkstra with an early exit at the goal. Self-loops are
//! skipped: they only add cost (−log P_kk ≥ 0) and never lead anywhere new. Ties break on the smaller node
//! index, so a search is deterministic.

use std::cmp::Ordering;
use std::collections::BinaryHeap;

use motion_db::Level;

/// A path: node indices within the level, from start to goal, and its cost Σ −log P.
#[derive(Clone, Debug, PartialEq)]
pub struct Path {
    pub nodes: Vec<usize>,
    /// Σ −log P_kl along the path (so the path's probability is exp(−cost)).
    pub cost: f64,
}

#[derive(Copy, Clone, PartialEq)]
struct Entry {
    cost: f64,
    node: usize,
}
impl Eq for Entry {}
impl Ord for Entry {
    fn cmp(&self, other: &Self) -> Ordering {
        // Min-heap on cost, then on node index.
        other.cost.total_cmp(&self.cost).then_with(|| other.node.cmp(&self.node))
    }
}
impl PartialOrd for Entry {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}

/// Reusable buffers for searches on levels of up to any size (grown on demand).
#[derive(Default)]
pub struct Search {
    dist: Vec<f64>,
    prev: Vec<usize>,
    heap: BinaryHeap<Entry>,
}

impl Search {
    /// The most probable path from `start` to `goal` (node indices of `level`), or `None` if the goal is
    /// unreachable. `start == goal` gives the one-node path of cost 0.
    pub fn shortest_path(&mut self, level: &Level<'_>, start: usize, goal: usize) -> Option<Path> {
        self.shortest_path_through(level, start, goal, |_| true)
    }

    /// As [`Search::shortest_path`] over the subgraph of the nodes for which `pass` holds: the most
    /// probable path all of whose nodes pass, or `None` if there is none (in particular if `start` or
    /// `goal` does not pass).
    pub fn shortest_path_through(
        &mut self,
        level: &Level<'_>,
        start: usize,
        goal: usize,
        pass: impl Fn(usize) -> bool,
    ) -> Option<Path> {
        let n = level.node_count();
        if start >= n || goal >= n || !pass(start) || !pass(goal) {
            return None;
        }
        self.dist.clear();
        self.dist.resize(n, f64::INFINITY);
        self.prev.clear();
        self.prev.resize(n, usize::MAX);
        self.heap.clear();
        self.dist[start] = 0.0;
        self.heap.push(Entry { cost: 0.0, node: start });
        while let Some(Entry { cost, node }) = self.heap.pop() {
            if node == goal {
                break;
            }
            if cost > self.dist[node] {
                continue;
            }
            for t in level.transitions(node) {
                if t.to == node || t.probability <= 0.0 || !pass(t.to) {
                    continue;
                }
                let c = cost - t.probability.ln();
                if c < self.dist[t.to] {
                    self.dist[t.to] = c;
                    self.prev[t.to] = node;
                    self.heap.push(Entry { cost: c, node: t.to });
                }
            }
        }
        if !self.dist[goal].is_finite() {
            return None;
        }
        let mut nodes = vec![goal];
        let mut at = goal;
        while at != start {
            at = self.prev[at];
            nodes.push(at);
        }
        nodes.reverse();
        Some(Path { nodes, cost: self.dist[goal] })
    }
}
