//! What `reach` needs of a teaching scenario file (`scenarios/*.toml`, read in full by the simulated
//! human): the movements' names and start configurations.

use std::path::Path;

use serde::Deserialize;

#[derive(Deserialize)]
struct File {
    movement: Vec<Movement>,
}

#[derive(Deserialize)]
struct Movement {
    name: String,
    points: Vec<Vec<f64>>,
}

/// One movement of a scenario: its name, start and goal configurations [rad].
#[derive(Clone, Debug, PartialEq)]
pub struct Endpoints {
    pub name: String,
    pub start: Vec<f64>,
    pub goal: Vec<f64>,
}

/// Every movement's endpoints, in file order.
pub fn movements(path: &Path) -> Result<Vec<Endpoints>, String> {
    let text = std::fs::read_to_string(path).map_err(|e| format!("cannot read {}: {e}", path.display()))?;
    let f: File = toml::from_str(&text).map_err(|e| format!("{}: {e}", path.display()))?;
    f.movement
        .into_iter()
        .map(|m| match (m.points.first(), m.points.last()) {
            (Some(a), Some(b)) => Ok(Endpoints { name: m.name, start: a.clone(), goal: b.clone() }),
            _ => Err(format!("{}: movement {:?} has no points", path.display(), m.name)),
        })
        .collect()
}
