//! The paper's figures as PNG files for the `reach paper` report (see `docs/figures.md`):
//!
//! | figure | function | shows |
//! |---|---|---|
//! | Fig. 3 | [`controller_comparison`] | e(t) of eq. 20 of a demonstrated movement with C_high, C_low, C_low + τ_ff |
//! | Fig. 4 | [`task_space`] with [`TaskSpaceView::Oblique`] | demonstrated and synthesized flange paths, oblique 3D view |
//! | Fig. 5 | [`task_space`] with [`TaskSpaceView::Planes`] | the same paths projected on the x-y, x-z, y-z planes |
//! | Fig. 6 | [`synthesized_tracking`] | e(t) of the synthesized movements with C_low + τ_ff at each κ |
//!
//! [`write_paper_figures`] writes all four into a directory. The inputs are plain data: labelled time
//! series ([`Series`], from [`RunSamples`] by [`Series::tracking_error`]) grouped per task ([`TaskRuns`], one
//! panel each), and labelled joint-space paths ([`JointPath`], from a run's `q_desired` or a CMP's rollout)
//! turned into flange positions by the URDF model's forward kinematics ([`flange_path`]).
//!
//! Labels may use `_{sub}` and `^{sup}` markup (`C_{low} + τ_{ff}`); [`controller_label`] gives the paper's.
//! Rendering is our own small raster ([`canvas`]) with DejaVu Sans embedded from the `dejavu` crate, so a
//! machine without system fonts renders the same PNGs. Nothing here panics on bad input: every function
//! checks its data and returns a [`FigureError`] that names the offending series.

pub mod canvas;
pub mod plot;

use std::path::{Path, PathBuf};

use executor::controller::Controller;
use executor::run::RunSamples;
use plant_sim::dynamics::flange_position;
use plant_sim::RobotModel;

use canvas::{Dash, Marker, Rgb};
use plot::{Axis, Layout, Line, Oblique, Panel, Scale};

/// Why a figure could not be drawn or written.
#[derive(Debug, thiserror::Error)]
pub enum FigureError {
    #[error("{what}: nothing to plot ({detail})")]
    Empty { what: String, detail: String },
    #[error("{what}: {time} time stamps but {values} values; they must be as many")]
    LengthMismatch { what: String, time: usize, values: usize },
    #[error("{what}: sample {index} is {value}; every value must be finite")]
    NotFinite { what: String, index: usize, value: f64 },
    #[error("{what}: {detail}")]
    Dof { what: String, detail: String },
    #[error("writing {path}: {source}")]
    Write { path: PathBuf, source: std::io::Error },
    #[error("encoding the PNG: {0}")]
    Encode(String),
}

/// A labelled time series: e(t) of one run [s, rad²].
#[derive(Clone, Debug, PartialEq)]
pub struct Series {
    pub label: String,
    /// Seconds since the movement started.
    pub time: Vec<f64>,
    pub values: Vec<f64>,
}

impl Series {
    pub fn new(label: impl Into<String>, time: Vec<f64>, values: Vec<f64>) -> Self {
        Self { label: label.into(), time, values }
    }

    /// e(t) of eq. 20 of a run: its `time` and `tracking_error`.
    pub fn tracking_error(label: impl Into<String>, samples: &RunSamples) -> Self {
        Self::new(label, samples.time.clone(), samples.tracking_error.clone())
    }

    fn check(&self, what: &str) -> Result<(), FigureError> {
        let what = format!("{what}, series '{}'", self.label);
        if self.time.len() != self.values.len() {
            return Err(FigureError::LengthMismatch {
                what,
                time: self.time.len(),
                values: self.values.len(),
            });
        }
        if self.time.len() < 2 {
            return Err(FigureError::Empty {
                what,
                detail: format!("{} samples, at least 2 needed", self.time.len()),
            });
        }
        for (index, &value) in self.time.iter().chain(&self.values).enumerate() {
            if !value.is_finite() {
                return Err(FigureError::NotFinite { what, index: index % self.time.len(), value });
            }
        }
        Ok(())
    }
}

/// The runs of one task: one panel of Fig. 3 or Fig. 6.
#[derive(Clone, Debug, PartialEq)]
pub struct TaskRuns {
    /// "Task1", "Task12", …
    pub task: String,
    pub runs: Vec<Series>,
}

impl TaskRuns {
    pub fn new(task: impl Into<String>, runs: Vec<Series>) -> Self {
        Self { task: task.into(), runs }
    }
}

/// The legend label of a controller in the paper's notation (markup).
pub fn controller_label(controller: Controller) -> &'static str {
    match controller {
        Controller::High => "C_{high}",
        Controller::Low => "C_{low}",
        Controller::LowWithFeedForward => "C_{low} + τ_{ff}",
    }
}

/// The time axis of Fig. 6.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum TimeAxis {
    /// Seconds of each run: a run at κ = 2 lasts twice as long as at κ = 1.
    #[default]
    Seconds,
    /// Time over each run's duration, t / T ∈ [0, 1]: the runs at every κ on top of each other.
    Normalised,
}

/// Whether a path was demonstrated or synthesized (its colour family and stroke).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PathKind {
    Demonstrated,
    Synthesized,
}

/// A labelled joint-space path: `q` row-major, one row of `dof` joint angles [rad] per sample.
#[derive(Clone, Debug, PartialEq)]
pub struct JointPath {
    pub label: String,
    pub kind: PathKind,
    pub dof: usize,
    pub q: Vec<f64>,
}

impl JointPath {
    /// From a flat row-major array (as in [`RunSamples`]).
    pub fn from_flat(label: impl Into<String>, kind: PathKind, dof: usize, q: Vec<f64>) -> Self {
        Self { label: label.into(), kind, dof, q }
    }

    /// From rows of joint angles; every row as wide as the first.
    pub fn from_rows(
        label: impl Into<String>,
        kind: PathKind,
        rows: &[Vec<f64>],
    ) -> Result<Self, FigureError> {
        let label = label.into();
        let dof = rows.first().map_or(0, Vec::len);
        if let Some((k, r)) = rows.iter().enumerate().find(|(_, r)| r.len() != dof) {
            return Err(FigureError::Dof {
                what: format!("path '{label}'"),
                detail: format!("row {k} has {} joints, row 0 has {dof}", r.len()),
            });
        }
        Ok(Self { label, kind, dof, q: rows.concat() })
    }

    /// The desired joint path `q_d` a run followed.
    pub fn desired(label: impl Into<String>, kind: PathKind, samples: &RunSamples) -> Self {
        Self::from_flat(label, kind, samples.dof, samples.q_desired.clone())
    }

    /// The positions of a DMP rollout (e.g. `cmp.kinematic().rollout(1.0, 0.01)?`).
    pub fn from_rollout(label: impl Into<String>, kind: PathKind, rollout: &primitives::Rollout) -> Self {
        let dof = rollout.positions.ncols();
        let q = (0..rollout.len()).flat_map(|k| rollout.position(k)).collect();
        Self::from_flat(label, kind, dof, q)
    }

    fn rows(&self) -> usize {
        self.q.len().checked_div(self.dof).unwrap_or(0)
    }
}

/// The flange (end-effector) position [m] in the base frame at every row of `path`, by the forward
/// kinematics of `model` (`plant_sim::dynamics::flange_position`).
pub fn flange_path(model: &RobotModel, path: &JointPath) -> Result<Vec<[f64; 3]>, FigureError> {
    let what = format!("path '{}'", path.label);
    if path.dof != model.dof() {
        return Err(FigureError::Dof {
            what,
            detail: format!("{} joints per row, the model '{}' has {}", path.dof, model.name(), model.dof()),
        });
    }
    if !path.q.len().is_multiple_of(path.dof) {
        return Err(FigureError::Dof {
            what,
            detail: format!("{} values are not whole rows of {} joints", path.q.len(), path.dof),
        });
    }
    if path.rows() < 2 {
        return Err(FigureError::Empty {
            what,
            detail: format!("{} samples, at least 2 needed", path.rows()),
        });
    }
    if let Some((index, &value)) = path.q.iter().enumerate().find(|(_, v)| !v.is_finite()) {
        return Err(FigureError::NotFinite { what, index: index / path.dof, value });
    }
    Ok(path
        .q
        .chunks_exact(path.dof)
        .map(|q| {
            let p = flange_position(model, q);
            [p.x, p.y, p.z]
        })
        .collect())
}

/// Colours: the paper's Fig. 3 green, red, blue first, then more of the same family (matplotlib's tab10).
const PALETTE: [Rgb; 6] = [
    Rgb(44, 160, 44),
    Rgb(214, 39, 40),
    Rgb(31, 119, 180),
    Rgb(255, 127, 14),
    Rgb(148, 103, 189),
    Rgb(140, 86, 75),
];
/// Demonstrations: blues; synthesized: reds and oranges (the paper's Figs. 4-5).
const DEMONSTRATED: [Rgb; 3] = [Rgb(31, 119, 180), Rgb(23, 190, 207), Rgb(106, 81, 163)];
const SYNTHESIZED: [Rgb; 3] = [Rgb(214, 39, 40), Rgb(255, 127, 14), Rgb(140, 86, 75)];
/// κ = 1, 2, 3 in Fig. 6: blue, orange, purple.
const KAPPA: [Rgb; 4] = [Rgb(31, 119, 180), Rgb(255, 127, 14), Rgb(148, 103, 189), Rgb(44, 160, 44)];

fn e_axis() -> Axis {
    Axis { label: "e(t) [rad^{2}]".into(), scale: Scale::Log, tight: false }
}

fn tracking_panels(
    what: &str,
    tasks: &[TaskRuns],
    palette: &[Rgb],
    time_axis: TimeAxis,
) -> Result<Vec<Panel>, FigureError> {
    if tasks.is_empty() {
        return Err(FigureError::Empty { what: what.into(), detail: "no tasks".into() });
    }
    let mut panels = Vec::new();
    for t in tasks {
        let w = format!("{what}, task '{}'", t.task);
        if t.runs.is_empty() {
            return Err(FigureError::Empty { what: w, detail: "no runs".into() });
        }
        let mut lines = Vec::new();
        for (i, s) in t.runs.iter().enumerate() {
            s.check(&w)?;
            let (t0, t1) = (s.time[0], s.time[s.time.len() - 1]);
            let scale = match time_axis {
                TimeAxis::Seconds => 1.0,
                TimeAxis::Normalised if t1 > t0 => 1.0 / (t1 - t0),
                TimeAxis::Normalised => {
                    return Err(FigureError::Empty {
                        what: format!("{w}, series '{}'", s.label),
                        detail: format!("it lasts {} s; normalising needs a positive duration", t1 - t0),
                    })
                }
            };
            let offset = if time_axis == TimeAxis::Normalised { t0 } else { 0.0 };
            lines.push(Line {
                label: Some(s.label.clone()),
                points: s.time.iter().zip(&s.values).map(|(t, v)| ((t - offset) * scale, *v)).collect(),
                color: palette[i % palette.len()],
                width: 2.2,
                dash: Dash::Solid,
                markers: vec![],
                marker_size: 0.0,
            });
        }
        let x_label = match time_axis {
            TimeAxis::Seconds => "t [s]",
            TimeAxis::Normalised => "t / T (time over the run's duration)",
        };
        panels.push(Panel {
            title: t.task.clone(),
            x: Axis { label: x_label.into(), scale: Scale::Linear, tight: true },
            y: e_axis(),
            lines,
            equal_aspect: false,
            oblique: None,
            legend_markers: vec![],
            legend_inside: true,
        });
    }
    Ok(panels)
}

fn encode(layout: &Layout) -> Result<Vec<u8>, FigureError> {
    plot::render(layout).to_png().map_err(|e| FigureError::Encode(e.to_string()))
}

/// Writes `png` to `path` (the directory must exist).
pub fn write_png(path: &Path, png: &[u8]) -> Result<(), FigureError> {
    std::fs::write(path, png).map_err(|source| FigureError::Write { path: path.to_path_buf(), source })
}

/// The e(t) figures' layout: one panel per task, stacked, 480 px each.
fn stacked(title: &str, panels: Vec<Panel>) -> Layout {
    Layout {
        width: 1300,
        height: 80 + 480 * panels.len(),
        title: Some(title.into()),
        cols: 1,
        panels,
        legend_below: false,
    }
}

/// Fig. 3 as PNG bytes: e(t) (log scale) of each task's runs, one panel per task. Runs given in the order
/// C_high, C_low, C_low + τ_ff are green, red and blue, as in the paper.
pub fn render_controller_comparison(tasks: &[TaskRuns]) -> Result<Vec<u8>, FigureError> {
    let panels = tracking_panels("Fig. 3", tasks, &PALETTE, TimeAxis::Seconds)?;
    encode(&stacked("Fig. 3 — tracking error e(t) (eq. 20) of demonstrated movements", panels))
}

/// Fig. 3 into `path`.
pub fn controller_comparison(path: &Path, tasks: &[TaskRuns]) -> Result<(), FigureError> {
    write_png(path, &render_controller_comparison(tasks)?)
}

/// Fig. 6 as PNG bytes: e(t) (log scale) of each synthesized task at each κ (label the runs "κ = 1", …),
/// one panel per task, over seconds of each run or normalised time.
pub fn render_synthesized_tracking(tasks: &[TaskRuns], time_axis: TimeAxis) -> Result<Vec<u8>, FigureError> {
    let panels = tracking_panels("Fig. 6", tasks, &KAPPA, time_axis)?;
    encode(&stacked("Fig. 6 — tracking error e(t) of the synthesized movements, C_{low} + τ_{ff}", panels))
}

/// Fig. 6 into `path`.
pub fn synthesized_tracking(path: &Path, tasks: &[TaskRuns], time_axis: TimeAxis) -> Result<(), FigureError> {
    write_png(path, &render_synthesized_tracking(tasks, time_axis)?)
}

/// A coordinate plane of the base frame.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Plane {
    XY,
    XZ,
    YZ,
}

impl Plane {
    fn axes(self) -> (usize, usize) {
        match self {
            Plane::XY => (0, 1),
            Plane::XZ => (0, 2),
            Plane::YZ => (1, 2),
        }
    }
}

/// How Figs. 4-5 look at the flange paths.
#[derive(Clone, Debug, PartialEq)]
pub enum TaskSpaceView {
    /// An oblique 3D view from azimuth and elevation [deg] (matplotlib's default is −60, 30), with the
    /// paths' shadows on the floor under the lowest point as a depth cue.
    Oblique { azimuth_deg: f64, elevation_deg: f64 },
    /// Orthographic projections, one panel each, equal aspect.
    Planes(Vec<Plane>),
}

impl TaskSpaceView {
    /// Fig. 4's view.
    pub fn oblique() -> Self {
        TaskSpaceView::Oblique { azimuth_deg: -60.0, elevation_deg: 25.0 }
    }
    /// Fig. 5's projections: x-y, x-z and y-z.
    pub fn planes() -> Self {
        TaskSpaceView::Planes(vec![Plane::XY, Plane::XZ, Plane::YZ])
    }
}

/// How much lighter than its path a shadow is.
const SHADOW: f64 = 0.78;

fn lighten(c: Rgb, f: f64) -> Rgb {
    let l = |v: u8| (v as f64 + (255.0 - v as f64) * f).round() as u8;
    Rgb(l(c.0), l(c.1), l(c.2))
}

/// The paths' styles: demonstrations dashed blues, synthesized solid reds, in order of each kind.
fn path_styles(paths: &[JointPath]) -> Vec<(Rgb, Dash, f64)> {
    let (mut d, mut s) = (0, 0);
    paths
        .iter()
        .map(|p| match p.kind {
            PathKind::Demonstrated => {
                d += 1;
                (DEMONSTRATED[(d - 1) % DEMONSTRATED.len()], Dash::Dashed(14.0, 7.0), 2.6)
            }
            PathKind::Synthesized => {
                s += 1;
                (SYNTHESIZED[(s - 1) % SYNTHESIZED.len()], Dash::Solid, 2.6)
            }
        })
        .collect()
}

/// A flange path with its start ● and end ■; a demonstration's markers are larger, so that those of a
/// synthesized path starting or ending at the same point leave a rim of them visible.
fn path_line(
    label: &str,
    kind: PathKind,
    pts: Vec<(f64, f64)>,
    (color, dash, width): (Rgb, Dash, f64),
) -> Line {
    let markers = vec![(pts[0], Marker::Circle), (pts[pts.len() - 1], Marker::Square)];
    let marker_size = if kind == PathKind::Demonstrated { 19.0 } else { 11.0 };
    Line { label: Some(label.to_string()), points: pts, color, width, dash, markers, marker_size }
}

/// Figs. 4-5 as PNG bytes: the flange paths of `paths` (forward kinematics of `model`), start ● and end ■.
pub fn render_task_space(
    model: &RobotModel,
    paths: &[JointPath],
    view: &TaskSpaceView,
) -> Result<Vec<u8>, FigureError> {
    if paths.is_empty() {
        return Err(FigureError::Empty { what: "task-space figure".into(), detail: "no paths".into() });
    }
    let flange: Vec<Vec<[f64; 3]>> = paths.iter().map(|p| flange_path(model, p)).collect::<Result<_, _>>()?;
    let styles = path_styles(paths);
    let legend_markers = vec![(Marker::Circle, "start".to_string()), (Marker::Square, "end".to_string())];
    let layout = match view {
        TaskSpaceView::Planes(planes) => {
            if planes.is_empty() {
                return Err(FigureError::Empty { what: "Fig. 5".into(), detail: "no planes".into() });
            }
            let names = ["x [m]", "y [m]", "z [m]"];
            let panels = planes
                .iter()
                .map(|plane| {
                    let (a, b) = plane.axes();
                    let lines = paths
                        .iter()
                        .zip(&flange)
                        .zip(&styles)
                        .map(|((p, f), st)| {
                            path_line(&p.label, p.kind, f.iter().map(|v| (v[a], v[b])).collect(), *st)
                        })
                        .collect();
                    Panel {
                        title: format!("{}-{} plane", &names[a][..1], &names[b][..1]),
                        x: Axis { label: names[a].into(), scale: Scale::Linear, tight: false },
                        y: Axis { label: names[b].into(), scale: Scale::Linear, tight: false },
                        lines,
                        equal_aspect: true,
                        oblique: None,
                        legend_markers: legend_markers.clone(),
                        legend_inside: false,
                    }
                })
                .collect::<Vec<_>>();
            Layout {
                width: 620 * panels.len(),
                height: 740,
                title: Some("Fig. 5 — flange paths projected on the base frame's planes".into()),
                cols: panels.len(),
                panels,
                legend_below: true,
            }
        }
        &TaskSpaceView::Oblique { azimuth_deg, elevation_deg } => {
            let (az, el) = (azimuth_deg.to_radians(), elevation_deg.to_radians());
            if !(az.is_finite() && el.is_finite()) {
                return Err(FigureError::NotFinite {
                    what: "Fig. 4 view angle".into(),
                    index: 0,
                    value: az + el,
                });
            }
            let right = [-az.sin(), az.cos(), 0.0];
            let up = [-el.sin() * az.cos(), -el.sin() * az.sin(), el.cos()];
            let dot = |u: &[f64; 3], v: &[f64; 3]| u[0] * v[0] + u[1] * v[1] + u[2] * v[2];
            let project = |v: &[f64; 3]| (dot(&right, v), dot(&up, v));
            let floor = flange.iter().flatten().map(|v| v[2]).fold(f64::INFINITY, f64::min);
            let mut lines: Vec<Line> = flange
                .iter()
                .zip(&styles)
                .map(|(f, (c, _, _))| Line {
                    label: None,
                    points: f.iter().map(|v| project(&[v[0], v[1], floor])).collect(),
                    color: lighten(*c, SHADOW),
                    width: 1.6,
                    dash: Dash::Solid,
                    markers: vec![],
                    marker_size: 0.0,
                })
                .collect();
            lines.extend(
                paths
                    .iter()
                    .zip(&flange)
                    .zip(&styles)
                    .map(|((p, f), st)| path_line(&p.label, p.kind, f.iter().map(project).collect(), *st)),
            );
            let extent = flange
                .iter()
                .flatten()
                .flat_map(|v| {
                    let (x, y) = project(v);
                    [x, y]
                })
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| (lo.min(v), hi.max(v)));
            let span = (extent.1 - extent.0).max(1e-3);
            let bar = 10f64.powf((span / 4.0).log10().floor());
            let bar_label = if bar >= 1.0 {
                format!("{bar} m")
            } else {
                format!("{} cm", (bar * 100.0 * 1e6).round() / 1e6)
            };
            let triad = [0, 1, 2].map(|i| {
                let mut e = [0.0; 3];
                e[i] = 1.0;
                project(&e)
            });
            let panel = Panel {
                title: format!("oblique view (azimuth {azimuth_deg}°, elevation {elevation_deg}°), shadows on z = {floor:.2} m")
                    .replace('-', "−"),
                x: Axis { label: String::new(), scale: Scale::Linear, tight: false },
                y: Axis { label: String::new(), scale: Scale::Linear, tight: false },
                lines,
                equal_aspect: true,
                oblique: Some(Oblique { triad, scale_bar: (bar, bar_label) }),
                legend_markers,
                legend_inside: true,
            };
            Layout {
                width: 1100,
                height: 900,
                title: Some("Fig. 4 — demonstrated and synthesized flange paths in task space".into()),
                cols: 1,
                panels: vec![panel],
                legend_below: false,
            }
        }
    };
    encode(&layout)
}

/// Fig. 4 (oblique) or Fig. 5 (planes) into `path`.
pub fn task_space(
    path: &Path,
    model: &RobotModel,
    paths: &[JointPath],
    view: &TaskSpaceView,
) -> Result<(), FigureError> {
    write_png(path, &render_task_space(model, paths, view)?)
}

/// Everything the four figures of `reach paper` need.
#[derive(Clone, Debug)]
pub struct PaperFigures {
    /// Fig. 3: per demonstrated task, e(t) with C_high, C_low, C_low + τ_ff (in that order) at κ = 1.
    pub demonstrated_runs: Vec<TaskRuns>,
    /// Fig. 6: per synthesized task, e(t) with C_low + τ_ff at each κ.
    pub synthesized_runs: Vec<TaskRuns>,
    /// Figs. 4-5: the demonstrated and synthesized joint paths.
    pub paths: Vec<JointPath>,
    pub time_axis: TimeAxis,
}

/// Writes `fig3_controllers.png`, `fig4_task_space.png`, `fig5_task_space_planes.png` and
/// `fig6_synthesized.png` into `dir` (created if missing); returns their paths.
pub fn write_paper_figures(
    dir: &Path,
    model: &RobotModel,
    figures: &PaperFigures,
) -> Result<Vec<PathBuf>, FigureError> {
    std::fs::create_dir_all(dir).map_err(|source| FigureError::Write { path: dir.to_path_buf(), source })?;
    let out = [
        ("fig3_controllers.png", render_controller_comparison(&figures.demonstrated_runs)?),
        ("fig4_task_space.png", render_task_space(model, &figures.paths, &TaskSpaceView::oblique())?),
        ("fig5_task_space_planes.png", render_task_space(model, &figures.paths, &TaskSpaceView::planes())?),
        ("fig6_synthesized.png", render_synthesized_tracking(&figures.synthesized_runs, figures.time_axis)?),
    ];
    let mut written = Vec::new();
    for (name, png) in out {
        let path = dir.join(name);
        write_png(&path, &png)?;
        written.push(path);
    }
    Ok(written)
}

#[cfg(test)]
mod tests;
