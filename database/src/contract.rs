//! The motion database's own types and the contract's ([`protocol::msg::db`]): the build parameters a
//! request carries and the statistics a job reports are the contract's, the algorithm takes and gives its
//! own (so that `motion-db` stays a library without zenoh); these functions map one to the other.

use motion_db::Representative;
use protocol::msg::db as wire;

/// The request's build parameters as the algorithm takes them.
pub fn build_parameters(p: &wire::BuildParameters) -> motion_db::BuildParameters {
    motion_db::BuildParameters {
        sampling_interval_s: p.sampling_interval_s,
        split_threshold: p.split_threshold,
        velocity_scale_s: p.velocity_scale_s,
        max_kmeans_iterations: p.max_kmeans_iterations,
        max_levels: p.max_levels,
    }
}

/// The parameters a database was built with, as the contract reports them.
pub fn wire_parameters(p: &motion_db::BuildParameters) -> wire::BuildParameters {
    wire::BuildParameters {
        sampling_interval_s: p.sampling_interval_s,
        split_threshold: p.split_threshold,
        velocity_scale_s: p.velocity_scale_s,
        max_kmeans_iterations: p.max_kmeans_iterations,
        max_levels: p.max_levels,
    }
}

/// A finished build's figures, as the contract reports them.
pub fn wire_statistics(s: motion_db::BuildStatistics) -> wire::BuildStatistics {
    wire::BuildStatistics {
        samples: s.samples,
        levels: s.levels,
        tree_nodes: s.tree_nodes,
        nodes_per_level: s.nodes_per_level,
        edges_per_level: s.edges_per_level,
        splits: s.splits,
        unconverged_splits: s.unconverged_splits,
        max_kmeans_iterations_used: s.max_kmeans_iterations_used,
        stopped_below_threshold: s.stopped_below_threshold,
        stopped_indivisible: s.stopped_indivisible,
        stopped_at_level_limit: s.stopped_at_level_limit,
    }
}

/// `NodeReply::representative`'s name of a node's representative.
pub fn representative_name(r: Representative) -> &'static str {
    match r {
        Representative::Mean => "mean",
        Representative::Start { .. } => "start",
        Representative::Final { .. } => "final",
        Representative::StartAndFinal { .. } => "start_and_final",
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The contract documents the defaults a build request without parameters gets; the algorithm's
    /// defaults must be the same numbers, both ways.
    #[test]
    fn the_contract_and_the_algorithm_agree_on_the_defaults() {
        assert_eq!(
            build_parameters(&wire::BuildParameters::default()),
            motion_db::BuildParameters::default()
        );
        assert_eq!(wire_parameters(&motion_db::BuildParameters::default()), wire::BuildParameters::default());
    }
}
