//! What `reach` needs of a teaching scenario file (`scenarios/*.toml`, read in full by the simulated
//! human): the movements' names and start configurations.

use std::path::Path;

use serde::Deserialize;

use crate::error::{Error, Result};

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
pub fn movements(path: &Path) -> Result<Vec<Endpoints>> {
    let bad = |reason: String| Error::Scenario { path: path.to_path_buf(), reason };
    let text = std::fs::read_to_string(path).map_err(|e| bad(format!("cannot read it: {e}")))?;
    let f: File = toml::from_str(&text).map_err(|e| bad(e.to_string()))?;
    f.movement
        .into_iter()
        .map(|m| match (m.points.first(), m.points.last()) {
            (Some(a), Some(b)) => Ok(Endpoints { name: m.name, start: a.clone(), goal: b.clone() }),
            _ => Err(bad(format!("movement {:?} has no points", m.name))),
        })
        .collect()
}

/// The movements named in `names`, in that order (`None`: all of them); an unknown or repeated name is
/// an error that lists the scenario's movements.
pub fn select(all: Vec<Endpoints>, names: Option<&[String]>) -> std::result::Result<Vec<Endpoints>, String> {
    let Some(names) = names else {
        return Ok(all);
    };
    let known = || all.iter().map(|m| m.name.as_str()).collect::<Vec<_>>().join(", ");
    let mut out: Vec<Endpoints> = Vec::with_capacity(names.len());
    for n in names {
        if out.iter().any(|m| &m.name == n) {
            return Err(format!("movement {n:?} is named twice"));
        }
        match all.iter().find(|m| &m.name == n) {
            Some(m) => out.push(m.clone()),
            None => return Err(format!("it has no movement {n:?} (it has {})", known())),
        }
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn endpoints(names: &[&str]) -> Vec<Endpoints> {
        names.iter().map(|n| Endpoints { name: n.to_string(), start: vec![0.0], goal: vec![1.0] }).collect()
    }

    #[test]
    fn a_selection_keeps_its_order_and_names_what_is_unknown() {
        let all = endpoints(&["a", "b", "c"]);
        let names = |v: Vec<Endpoints>| v.into_iter().map(|m| m.name).collect::<Vec<_>>();
        assert_eq!(names(select(all.clone(), None).unwrap()), ["a", "b", "c"]);
        let pick = vec!["c".to_string(), "a".to_string()];
        assert_eq!(names(select(all.clone(), Some(&pick)).unwrap()), ["c", "a"]);
        let e = select(all.clone(), Some(&["x".to_string()])).unwrap_err();
        assert!(e.contains("no movement \"x\" (it has a, b, c)"), "{e}");
        let e = select(all, Some(&["a".to_string(), "a".to_string()])).unwrap_err();
        assert!(e.contains("named twice"), "{e}");
    }
}
