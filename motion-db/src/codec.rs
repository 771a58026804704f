//! Binary persistence of a [`MotionDatabase`] (the BLOB the store keeps).
//!
//! Layout (all integers and floats little-endian; `vec<T>` = u64 length + the elements; `str` = u64 byte
//! length + UTF-8):
//! ```text
//! b"REACHMDB"  u32 format_version (= FORMAT_VERSION)
//! parameters   f64 sampling_interval_s, f64 split_threshold, u32 max_kmeans_iterations, u32 max_levels,
//!              f64 velocity_scale_s
//! u64 dof      vec<f64> time_scales
//! u64 count    count × (str name, u64 samples)            -- demonstrations
//! tree         u64 node_count, then the BinaryTree arrays (clustering state: velocities × velocity_scale_s) in declaration order (vec<u32|u8|f64>)
//! u64 levels   levels × (u32 level, 9 × vec<u32>)         -- TransitionGraph arrays in declaration order
//! u64 fnv1a64 of every preceding byte
//! ```
//! f64 are stored as their IEEE-754 bits, so a round trip is bit-exact, and the same database always
//! encodes to the same bytes. Decoding checks the checksum and every size and index, so a damaged blob is an
//! error, never a panic later.

use super::binary_tree::{BinaryTree, Representative, StopReason, NONE};
use super::transition_graph::TransitionGraph;
use super::{BuildParameters, DemonstrationInfo, MotionDatabase};
use crate::error::{Error, Result};

/// Version of the binary layout written by [`MotionDatabase::to_bytes`].
/// Version 2 added `velocity_scale_s`; a version-1 database must be rebuilt.
pub const FORMAT_VERSION: u32 = 2;
const MAGIC: &[u8; 8] = b"REACHMDB";

pub(crate) fn fnv1a64(bytes: &[u8]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for &b in bytes {
        h ^= u64::from(b);
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    h
}

struct Writer(Vec<u8>);

impl Writer {
    fn u32(&mut self, v: u32) {
        self.0.extend_from_slice(&v.to_le_bytes());
    }
    fn u64(&mut self, v: u64) {
        self.0.extend_from_slice(&v.to_le_bytes());
    }
    fn f64(&mut self, v: f64) {
        self.0.extend_from_slice(&v.to_bits().to_le_bytes());
    }
    fn str(&mut self, s: &str) {
        self.u64(s.len() as u64);
        self.0.extend_from_slice(s.as_bytes());
    }
    fn u8s(&mut self, v: &[u8]) {
        self.u64(v.len() as u64);
        self.0.extend_from_slice(v);
    }
    fn u32s(&mut self, v: &[u32]) {
        self.u64(v.len() as u64);
        self.0.reserve(4 * v.len());
        v.iter().for_each(|&x| self.u32(x));
    }
    fn f64s(&mut self, v: &[f64]) {
        self.u64(v.len() as u64);
        self.0.reserve(8 * v.len());
        v.iter().for_each(|&x| self.f64(x));
    }
}

struct Reader<'a> {
    bytes: &'a [u8],
    at: usize,
}

fn corrupt(detail: impl Into<String>) -> Error {
    Error::CorruptMotionDatabase { detail: detail.into() }
}

impl<'a> Reader<'a> {
    fn take(&mut self, n: usize, what: &str) -> Result<&'a [u8]> {
        if self.bytes.len() - self.at < n {
            return Err(corrupt(format!(
                "truncated: {what} needs {n} bytes at offset {}, only {} left",
                self.at,
                self.bytes.len() - self.at
            )));
        }
        let s = &self.bytes[self.at..self.at + n];
        self.at += n;
        Ok(s)
    }
    fn u32(&mut self, what: &str) -> Result<u32> {
        Ok(u32::from_le_bytes(self.take(4, what)?.try_into().expect("4 bytes")))
    }
    fn u64(&mut self, what: &str) -> Result<u64> {
        Ok(u64::from_le_bytes(self.take(8, what)?.try_into().expect("8 bytes")))
    }
    fn f64(&mut self, what: &str) -> Result<f64> {
        Ok(f64::from_bits(self.u64(what)?))
    }
    fn len(&mut self, element: usize, what: &str) -> Result<usize> {
        let n = self.u64(what)?;
        let left = (self.bytes.len() - self.at) as u64;
        if n.checked_mul(element as u64).is_none_or(|b| b > left) {
            return Err(corrupt(format!("{what}: length {n} exceeds the {left} bytes left")));
        }
        Ok(n as usize)
    }
    fn str(&mut self, what: &str) -> Result<String> {
        let n = self.len(1, what)?;
        String::from_utf8(self.take(n, what)?.to_vec()).map_err(|_| corrupt(format!("{what}: not UTF-8")))
    }
    fn u8s(&mut self, what: &str) -> Result<Vec<u8>> {
        let n = self.len(1, what)?;
        Ok(self.take(n, what)?.to_vec())
    }
    fn u32s(&mut self, what: &str) -> Result<Vec<u32>> {
        let n = self.len(4, what)?;
        let b = self.take(4 * n, what)?;
        Ok(b.chunks_exact(4).map(|c| u32::from_le_bytes(c.try_into().expect("4 bytes"))).collect())
    }
    fn f64s(&mut self, what: &str) -> Result<Vec<f64>> {
        let n = self.len(8, what)?;
        let b = self.take(8 * n, what)?;
        Ok(b.chunks_exact(8).map(|c| f64::from_bits(u64::from_le_bytes(c.try_into().expect("8")))).collect())
    }
}

impl MotionDatabase {
    /// Serializes to the versioned binary format of [`codec`](self). Deterministic and bit-exact.
    pub fn to_bytes(&self) -> Vec<u8> {
        let mut w = Writer(Vec::new());
        w.0.extend_from_slice(MAGIC);
        w.u32(FORMAT_VERSION);
        let p = &self.parameters;
        w.f64(p.sampling_interval_s);
        w.f64(p.split_threshold);
        w.u32(p.max_kmeans_iterations);
        w.u32(p.max_levels);
        w.f64(p.velocity_scale_s);
        w.u64(self.dof as u64);
        w.f64s(&self.time_scales);
        w.u64(self.demonstrations.len() as u64);
        for d in &self.demonstrations {
            w.str(&d.name);
            w.u64(d.samples as u64);
        }
        let t = &self.tree;
        w.u64(t.len() as u64);
        w.u32s(&t.level);
        w.u32s(&t.parent);
        w.u32s(&t.first_child);
        w.u8s(&t.stop);
        w.u32s(&t.kmeans_iterations);
        w.u8s(&t.kmeans_converged);
        w.u32s(&t.sample_count);
        w.u32s(&t.visit_count);
        w.f64s(&t.mean_distance);
        w.f64s(&t.bounding_radius);
        w.f64s(&t.mean_phase);
        w.f64s(&t.mean_state);
        w.f64s(&t.representative);
        w.u8s(&t.representative_kind);
        w.u32s(&t.representative_demonstration);
        w.f64s(&t.split_normal);
        w.f64s(&t.slab);
        w.f64s(&t.mean_torque);
        w.f64s(&t.mean_duration);
        w.u32s(&t.demonstration_offsets);
        w.u32s(&t.demonstration_ids);
        w.u64(self.levels.len() as u64);
        for g in &self.levels {
            w.u32(g.level);
            for v in [
                &g.nodes,
                &g.by_id,
                &g.edge_offsets,
                &g.edge_targets,
                &g.edge_counts,
                &g.successor_counts,
                &g.path_offsets,
                &g.path_nodes,
                &g.path_samples,
            ] {
                w.u32s(v);
            }
        }
        let checksum = fnv1a64(&w.0);
        w.u64(checksum);
        w.0
    }

    /// Reads the format written by [`MotionDatabase::to_bytes`], checking version, checksum and structure.
    pub fn from_bytes(bytes: &[u8]) -> Result<Self> {
        if bytes.len() < MAGIC.len() + 4 + 8 || &bytes[..MAGIC.len()] != MAGIC {
            return Err(corrupt("does not start with the REACHMDB magic: not a serialized motion database"));
        }
        let version = u32::from_le_bytes(bytes[8..12].try_into().expect("4 bytes"));
        if version != FORMAT_VERSION {
            return Err(Error::UnsupportedFormatVersion { found: version, supported: FORMAT_VERSION });
        }
        let (body, tail) = bytes.split_at(bytes.len() - 8);
        let stored = u64::from_le_bytes(tail.try_into().expect("8 bytes"));
        let computed = fnv1a64(body);
        if stored != computed {
            return Err(corrupt(format!(
                "checksum mismatch (stored {stored:#018x}, computed {computed:#018x})"
            )));
        }
        let mut r = Reader { bytes: body, at: 12 };
        let parameters = BuildParameters {
            sampling_interval_s: r.f64("sampling_interval_s")?,
            split_threshold: r.f64("split_threshold")?,
            max_kmeans_iterations: r.u32("max_kmeans_iterations")?,
            max_levels: r.u32("max_levels")?,
            velocity_scale_s: r.f64("velocity_scale_s")?,
        };
        let dof = r.u64("dof")?;
        // A database holds at least one state of 2·dof f64 (the root's mean): a dof the bytes cannot hold is
        // corrupt, and bounding it keeps every size derived from it (2·dof, nodes × 2·dof) from overflowing.
        if dof == 0 || dof > (body.len() / 16) as u64 {
            return Err(corrupt(format!("dof = {dof} for {} bytes", bytes.len())));
        }
        let dof = dof as usize;
        let time_scales = r.f64s("time_scales")?;
        let count = r.len(16, "demonstrations")?;
        let mut demonstrations = Vec::with_capacity(count);
        for _ in 0..count {
            let name = r.str("demonstration name")?;
            let samples = r.u64("demonstration samples")? as usize;
            demonstrations.push(DemonstrationInfo { name, samples });
        }
        let _nodes = r.u64("node count")?;
        let tree = BinaryTree {
            dim: 2 * dof,
            dof,
            time_scale_count: time_scales.len(),
            level: r.u32s("level")?,
            parent: r.u32s("parent")?,
            first_child: r.u32s("first_child")?,
            stop: r.u8s("stop")?,
            kmeans_iterations: r.u32s("kmeans_iterations")?,
            kmeans_converged: r.u8s("kmeans_converged")?,
            sample_count: r.u32s("sample_count")?,
            visit_count: r.u32s("visit_count")?,
            mean_distance: r.f64s("mean_distance")?,
            bounding_radius: r.f64s("bounding_radius")?,
            mean_phase: r.f64s("mean_phase")?,
            mean_state: r.f64s("mean_state")?,
            representative: r.f64s("representative")?,
            representative_kind: r.u8s("representative_kind")?,
            representative_demonstration: r.u32s("representative_demonstration")?,
            split_normal: r.f64s("split_normal")?,
            slab: r.f64s("slab")?,
            mean_torque: r.f64s("mean_torque")?,
            mean_duration: r.f64s("mean_duration")?,
            demonstration_offsets: r.u32s("demonstration_offsets")?,
            demonstration_ids: r.u32s("demonstration_ids")?,
        };
        let level_count = r.len(4, "levels")?;
        let mut levels = Vec::with_capacity(level_count);
        for _ in 0..level_count {
            levels.push(TransitionGraph {
                level: r.u32("level number")?,
                nodes: r.u32s("level nodes")?,
                by_id: r.u32s("level by_id")?,
                edge_offsets: r.u32s("edge_offsets")?,
                edge_targets: r.u32s("edge_targets")?,
                edge_counts: r.u32s("edge_counts")?,
                successor_counts: r.u32s("successor_counts")?,
                path_offsets: r.u32s("path_offsets")?,
                path_nodes: r.u32s("path_nodes")?,
                path_samples: r.u32s("path_samples")?,
            });
        }
        if r.at != body.len() {
            return Err(corrupt(format!("{} unexpected bytes after the last level", body.len() - r.at)));
        }
        let db = MotionDatabase { parameters, dof, time_scales, demonstrations, tree, levels };
        db.validate_structure()?;
        Ok(db)
    }

    /// Checks every size and index the accessors rely on.
    fn validate_structure(&self) -> Result<()> {
        let check = |ok: bool, what: &str| if ok { Ok(()) } else { Err(corrupt(what.to_owned())) };
        let t = &self.tree;
        let n = t.level.len();
        let (dim, dof, k) = (t.dim, t.dof, t.time_scale_count);
        let demos = self.demonstrations.len();
        check((1..1 << 20).contains(&dof), "dof out of range")?;
        check(self.parameters.validate().is_ok(), "invalid build parameters")?;
        check(self.time_scales.iter().all(|s| s.is_finite() && *s > 0.0), "invalid time scale")?;
        check(n >= 1 && demos >= 1 && !self.levels.is_empty(), "empty tree, library or level list")?;
        for (len, expected, what) in [
            (t.parent.len(), n, "parent"),
            (t.first_child.len(), n, "first_child"),
            (t.stop.len(), n, "stop"),
            (t.kmeans_iterations.len(), n, "kmeans_iterations"),
            (t.kmeans_converged.len(), n, "kmeans_converged"),
            (t.sample_count.len(), n, "sample_count"),
            (t.visit_count.len(), n, "visit_count"),
            (t.mean_distance.len(), n, "mean_distance"),
            (t.bounding_radius.len(), n, "bounding_radius"),
            (t.mean_phase.len(), n, "mean_phase"),
            (t.mean_state.len(), n * dim, "mean_state"),
            (t.representative.len(), n * dim, "representative"),
            (t.representative_kind.len(), n, "representative_kind"),
            (t.representative_demonstration.len(), n, "representative_demonstration"),
            (t.split_normal.len(), n * dim, "split_normal"),
            (t.slab.len(), 2 * n, "slab"),
            (t.mean_torque.len(), n * k * dof, "mean_torque"),
            (t.mean_duration.len(), n * k, "mean_duration"),
            (t.demonstration_offsets.len(), n + 1, "demonstration_offsets"),
        ] {
            check(len == expected, &format!("{what} has {len} entries, expected {expected}"))?;
        }
        // Every statistic a search or a plan computes with is a number: a NaN or an infinity in them is a
        // corrupt file, refused here rather than met later by the nearest-node search or a synthesis.
        // The slabs alone are unbounded at the root (−∞, ∞), never NaN.
        for (values, what) in [
            (&t.mean_distance, "mean_distance"),
            (&t.bounding_radius, "bounding_radius"),
            (&t.mean_phase, "mean_phase"),
            (&t.mean_state, "mean_state"),
            (&t.representative, "representative"),
            (&t.split_normal, "split_normal"),
            (&t.mean_torque, "mean_torque"),
            (&t.mean_duration, "mean_duration"),
        ] {
            if let Some(i) = values.iter().position(|x| !x.is_finite()) {
                return Err(corrupt(format!("{what}[{i}] is {}, not a finite number", values[i])));
            }
        }
        check(!t.slab.iter().any(|x| x.is_nan()), "a slab bound is NaN")?;
        check(t.level[0] == 1 && t.parent[0] == NONE, "node 0 is not the root")?;
        let total: usize = self.demonstrations.iter().map(|d| d.samples).sum();
        check(t.sample_count[0] as usize == total, "root sample count differs from the demonstrations")?;
        for i in 0..n {
            let c = t.first_child[i];
            if c != NONE {
                check(
                    c as usize > i
                        && (c as usize) + 1 < n
                        && t.level[c as usize] == t.level[i] + 1
                        && t.level[c as usize + 1] == t.level[i] + 1
                        && t.parent[c as usize] as usize == i
                        && t.parent[c as usize + 1] as usize == i
                        && t.stop[i] == 0,
                    "inconsistent children",
                )?;
            } else {
                check(
                    StopReason::from_u8(t.stop[i]).flatten().is_some(),
                    "unsplit node without stop reason",
                )?;
            }
            check(i == 0 || (t.parent[i] as usize) < i, "parent after child")?;
            let kind = Representative::decode(t.representative_kind[i], t.representative_demonstration[i]);
            check(
                kind.is_some_and(|r| {
                    r == Representative::Mean || (t.representative_demonstration[i] as usize) < demos
                }),
                "bad representative",
            )?;
            check(t.visit_count[i] >= 1 && t.sample_count[i] >= 1, "empty node")?;
        }
        let o = &t.demonstration_offsets;
        check(o[0] == 0 && o.windows(2).all(|w| w[0] <= w[1]), "demonstration_offsets not ascending")?;
        check(o[n] as usize == t.demonstration_ids.len(), "demonstration_offsets end")?;
        check(t.demonstration_ids.iter().all(|&j| (j as usize) < demos), "demonstration id out of range")?;

        for (l, g) in self.levels.iter().enumerate() {
            let level = l as u32 + 1;
            let m = g.nodes.len();
            check(g.level == level, "level numbers out of order")?;
            check(m >= 1 && g.by_id.len() == m, "level node lists")?;
            check(
                g.nodes.iter().all(|&id| (id as usize) < n && t.is_at_level(id, level)),
                "node not on level",
            )?;
            check(g.by_id.iter().all(|&b| (b as usize) < m), "by_id out of range")?;
            check(
                g.by_id.windows(2).all(|w| g.nodes[w[0] as usize] < g.nodes[w[1] as usize]),
                "by_id not strictly sorted",
            )?;
            let on_level = (0..n as u32).filter(|&id| t.is_at_level(id, level)).count();
            check(on_level == m, "level does not hold every node of its depth")?;
            let e = &g.edge_offsets;
            check(e.len() == m + 1 && e[0] == 0 && e.windows(2).all(|w| w[0] <= w[1]), "edge_offsets")?;
            check(
                e[m] as usize == g.edge_targets.len() && g.edge_counts.len() == g.edge_targets.len(),
                "edges",
            )?;
            check(g.edge_targets.iter().all(|&x| (x as usize) < m), "edge target out of range")?;
            check(g.successor_counts.len() == m, "successor_counts")?;
            let p = &g.path_offsets;
            check(p.len() == demos + 1 && p[0] == 0, "path_offsets")?;
            check(p.windows(2).all(|w| w[0] < w[1]), "empty or descending demonstration path")?;
            check(
                p[demos] as usize == g.path_nodes.len() && g.path_samples.len() == g.path_nodes.len(),
                "paths",
            )?;
            check(g.path_nodes.iter().all(|&x| (x as usize) < m), "path node out of range")?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::synthetic::SyntheticLibrary;

    /// A two-joint database of three hubs, built as the database builds one.
    fn small_database() -> MotionDatabase {
        let library = SyntheticLibrary {
            dof: 2,
            samples: 60,
            time_scales: vec![1.0],
            hubs: 3,
            ..SyntheticLibrary::reaching(60)
        }
        .library();
        MotionDatabase::build(&library, &crate::BuildParameters::default()).unwrap()
    }

    /// Found by fuzzing `MotionDatabase::from_bytes`: under a valid checksum, a NaN representative (its
    /// sibling pruned by a mean of -3e164) left the nearest search no node, and `nearest_node` panicked.
    /// Decoding now refuses a non-finite statistic, and the search still errs on a tree that leaves no node
    /// at a finite distance.
    #[test]
    fn a_tree_of_nan_representatives_is_corrupt_and_the_search_errs_on_one() {
        let mut db = small_database();
        db.tree.representative.iter_mut().for_each(|v| *v = f64::NAN);
        let e = MotionDatabase::from_bytes(&db.to_bytes()).unwrap_err();
        assert!(
            matches!(e, Error::CorruptMotionDatabase { .. })
                && e.to_string().contains("representative[0] is NaN"),
            "{e}"
        );
        db.tree.mean_state[3] = f64::INFINITY;
        db.tree.representative.iter_mut().for_each(|v| *v = 0.0);
        let e = MotionDatabase::from_bytes(&db.to_bytes()).unwrap_err();
        assert!(e.to_string().contains("mean_state[3] is inf"), "{e}");
        db.tree.mean_state[3] = 0.0;
        db.tree.representative.iter_mut().for_each(|v| *v = f64::NAN);
        let level = db.deepest_level();
        for e in [
            level.nearest_node(&[0.0; 4]).unwrap_err(),
            level.nearest_node_brute_force(&[0.0; 4]).unwrap_err(),
        ] {
            assert!(e.to_string().contains("no node at a finite distance from the state"), "{e}");
        }
    }

    /// Found by fuzzing `MotionDatabase::from_bytes`: a dof of 2^63 under a valid checksum overflowed
    /// `2 * dof` (and would have sized every state array).
    #[test]
    fn a_dof_the_bytes_cannot_hold_is_corrupt() {
        let bytes = small_database().to_bytes();
        // dof follows the magic, the version and the parameters (f64, f64, u32, u32, f64).
        let at = MAGIC.len() + 4 + 8 + 8 + 4 + 4 + 8;
        assert_eq!(u64::from_le_bytes(bytes[at..at + 8].try_into().unwrap()), 2);
        for dof in [0, 1 << 63, bytes.len() as u64] {
            let mut b = bytes.clone();
            b[at..at + 8].copy_from_slice(&dof.to_le_bytes());
            let body = b.len() - 8;
            let sum = fnv1a64(&b[..body]);
            b[body..].copy_from_slice(&sum.to_le_bytes());
            let e = MotionDatabase::from_bytes(&b).unwrap_err();
            assert!(matches!(e, Error::CorruptMotionDatabase { .. }) && e.to_string().contains("dof"), "{e}");
        }
    }
}
