//! The planner's contract, `reach/planner/plan`: what to plan ([`PlanRequest`]: endpoints, κ, level) and
//! the plan ([`PlanReply`]: the node path, its demonstrations and switches, the sequence the synthesis
//! encodes ([`Synthesis`]: eq. 19's node means, or the demonstrations' own segments) and the synthesized
//! CMP). Body `reach/PlanRequest` (JSON) or selector parameters
//! `from=start:<demo>|final:<demo>|q:<q1>,…;to=…;kappa=1;level=auto|<n>;all_kappas=false;name=…;store=true`.

use primitives::FitReport;
use serde::{Deserialize, Serialize};

pub mod schema {
    pub const PLAN_REQUEST: &str = "reach/PlanRequest";
    pub const PLAN_REPLY: &str = "reach/PlanReply";
}

/// Reply of `reach/planner/plan`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PlanReply {
    pub plan: Plan,
    /// The motion database build the plan used.
    pub build: i64,
    /// Revision of the stored CMP (`None` with `store: false`).
    pub revision: Option<i64>,
    /// Whether joint limits were known (from the robot's info) to check `q` endpoints.
    pub limits_checked: bool,
    /// Wall time of loading (if the build changed), planning and storing [ms].
    pub load_ms: f64,
    pub plan_ms: f64,
    pub store_ms: f64,
}

/// Where a movement starts or ends.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
pub enum Endpoint {
    /// The first sample of a demonstration.
    Start(String),
    /// The last sample of a demonstration.
    Final(String),
    /// Any joint configuration [rad] (at rest): the nearest node of the level.
    Q(Vec<f64>),
}

/// Which level to search.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum LevelChoice {
    /// The deepest level with a path the demonstrations support (≥ 2 nodes, every node's d_k within the
    /// build's split threshold): with a fully built tree, the deepest level.
    #[default]
    Auto,
    /// This level (1 = the root).
    Number(usize),
}

impl Serialize for LevelChoice {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        match self {
            LevelChoice::Auto => s.serialize_str("auto"),
            LevelChoice::Number(n) => s.serialize_u64(*n as u64),
        }
    }
}

impl<'de> Deserialize<'de> for LevelChoice {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        #[derive(Deserialize)]
        #[serde(untagged)]
        enum Raw {
            Number(usize),
            Text(String),
        }
        match Raw::deserialize(d)? {
            Raw::Number(n) => Ok(LevelChoice::Number(n)),
            Raw::Text(t) => LevelChoice::parse(&t).map_err(serde::de::Error::custom),
        }
    }
}

impl LevelChoice {
    pub fn parse(text: &str) -> Result<Self, String> {
        match text {
            "auto" => Ok(LevelChoice::Auto),
            t => t
                .parse()
                .map(LevelChoice::Number)
                .map_err(|_| format!("level = {t:?}: expected a level number (1 = root) or \"auto\"")),
        }
    }
}

/// What to plan.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlanRequest {
    pub from: Endpoint,
    pub to: Endpoint,
    /// The time multiplier whose torques and durations the sequence uses (default 1).
    #[serde(default = "one")]
    pub kappa: f64,
    #[serde(default)]
    pub level: LevelChoice,
    /// Also fit torque DMPs for every other κ of the database (default: only `kappa`).
    #[serde(default)]
    pub all_kappas: bool,
    /// Name of the new CMP (default `synth-<from>-<to>`).
    #[serde(default)]
    pub name: Option<String>,
    /// Store the new CMP in the database (default true; replaces one of the same name).
    #[serde(default = "yes")]
    pub store: bool,
}

fn yes() -> bool {
    true
}

impl Endpoint {
    /// `start:NAME`, `final:NAME` or `q:q1,q2,…` (selector parameters).
    pub fn parse(text: &str) -> Result<Self, String> {
        match text.split_once(':') {
            Some(("start", n)) if !n.is_empty() => Ok(Endpoint::Start(n.into())),
            Some(("final", n)) if !n.is_empty() => Ok(Endpoint::Final(n.into())),
            Some(("q", list)) => list
                .split(',')
                .map(|x| x.trim().parse::<f64>().map_err(|_| format!("q: {x:?} is not a number")))
                .collect::<Result<Vec<_>, _>>()
                .map(Endpoint::Q),
            _ => Err(format!(
                "{text:?}: expected start:<demonstration>, final:<demonstration> or q:<q1>,<q2>,…"
            )),
        }
    }

    /// The endpoint in words, for messages (`the start of reach-a`).
    pub fn describe(&self) -> String {
        match self {
            Endpoint::Start(n) => format!("the start of {n}"),
            Endpoint::Final(n) => format!("the end of {n}"),
            Endpoint::Q(q) => format!("q = {q:?}"),
        }
    }
    /// Its demonstration's name (`q` for a configuration), for default plan names.
    pub fn short(&self) -> String {
        match self {
            Endpoint::Start(n) => n.clone(),
            Endpoint::Final(n) => n.clone(),
            Endpoint::Q(_) => "q".into(),
        }
    }
}

fn one() -> f64 {
    1.0
}

/// A node of the found path.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PathNode {
    /// Index within the level.
    pub index: usize,
    /// Tree node id.
    pub id: u32,
    /// Demonstrations that visit the node.
    pub demonstrations: Vec<String>,
}

/// Where the path leaves one demonstration for another.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Switch {
    /// Position in the path of the node where it switches: with [`Synthesis::NodeMeans`] the first node
    /// not visited by `from`; with [`Synthesis::DemonstrationSegments`] the node, visited by both, across
    /// which the movement blends from `from` into `to`.
    pub at: usize,
    pub from: String,
    pub to: String,
    /// Time of the switch at the plan's κ [s]: node `at`'s point of the sequence (node means), the middle
    /// of the blend (demonstration segments).
    pub time_s: f64,
}

/// How a path becomes a movement.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Synthesis {
    /// Eq. 19 as the paper prints it: every node of the path at the centre of its visit, with the node's
    /// mean state and mean torque (averages over every demonstration passing the node).
    NodeMeans,
    /// Along each stretch of the path that one demonstration passes node after node, that
    /// demonstration's own samples (its state and its learned torque at every κ, as the database sampled
    /// them); across a node where the path moves from one demonstration to another (visited by both), a
    /// C¹ blend of the two visits. A path along one demonstration reproduces it sample for sample.
    #[default]
    DemonstrationSegments,
}

impl Synthesis {
    /// `node-means` or `demonstration-segments` (command-line flags).
    pub fn parse(text: &str) -> Result<Self, String> {
        match text {
            "node-means" | "node_means" => Ok(Synthesis::NodeMeans),
            "demonstration-segments" | "demonstration_segments" => Ok(Synthesis::DemonstrationSegments),
            t => Err(format!("synthesis = {t:?}: expected node-means (eq. 19) or demonstration-segments")),
        }
    }

    pub fn label(self) -> &'static str {
        match self {
            Synthesis::NodeMeans => "node_means",
            Synthesis::DemonstrationSegments => "demonstration_segments",
        }
    }
}

/// The planner's answer (without storage details).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Plan {
    pub name: String,
    pub level: usize,
    /// Levels searched, deepest first.
    pub levels_tried: Vec<usize>,
    pub kappa: f64,
    pub path: Vec<PathNode>,
    /// log of the path's probability, Σ log P_kl.
    pub log_probability: f64,
    /// Demonstrations the path passes through, in order.
    pub demonstrations: Vec<String>,
    pub switches: Vec<Switch>,
    /// Which synthesis made `sequence`.
    pub synthesis: Synthesis,
    /// The sequence the synthesis made, times at `kappa`: eq. 19 (one point per node between the exact
    /// ends) or the demonstrations' samples and blends.
    pub sequence: Vec<SequencePoint>,
    pub synthesized: Synthesized,
}

/// One point of the sequence (an element of eq. 19, or a demonstration's sample).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SequencePoint {
    /// x̄ (eq. 16 layout: q1, q̇1, …, qd, q̇d; q̇ at κ = 1).
    pub state: Vec<f64>,
    /// τ̄_ff per requested κ (same order as the plan's κ list) [N·m].
    pub torques: Vec<Vec<f64>>,
    /// Time of this point at the planned κ [s].
    pub time_s: f64,
}

/// The new CMP and how well its DMPs reproduce the sequence's curves.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Synthesized {
    /// `primitives::Cmp` in its serde form.
    pub cmp: serde_json::Value,
    /// Duration at κ = 1 [s].
    pub duration_s: f64,
    pub kinematic_fit: FitReport,
    /// (κ, fit of its torque DMP).
    pub torque_fits: Vec<(f64, FitReport)>,
}
