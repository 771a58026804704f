//! Each figure rendered from synthetic but realistic data, decoded again and checked for its size and for
//! curves of every series' colour; bad input gives errors that name it.

use super::*;

/// Minimum-jerk blend 10τ³ − 15τ⁴ + 6τ⁵ and its derivative.
fn min_jerk(tau: f64) -> (f64, f64) {
    let t = tau.clamp(0.0, 1.0);
    (t * t * t * (10.0 + t * (-15.0 + 6.0 * t)), 30.0 * t * t * (1.0 - t) * (1.0 - t))
}

/// e(t) shaped like the squared speed of a minimum-jerk movement, at `level` rad², with a wobble.
fn tracking(label: &str, duration: f64, level: f64) -> Series {
    let time: Vec<f64> = (0..=(duration * 100.0) as usize).map(|k| k as f64 / 100.0).collect();
    let values = time
        .iter()
        .map(|t| level * (min_jerk(t / duration).1.powi(2) + 0.05) * (1.0 + 0.2 * (40.0 * t).sin()))
        .collect();
    Series::new(label, time, values)
}

fn joint_path(label: &str, kind: PathKind, start: [f64; 7], goal: [f64; 7]) -> JointPath {
    let rows: Vec<Vec<f64>> = (0..=100)
        .map(|k| {
            let s = min_jerk(k as f64 / 100.0).0;
            start.iter().zip(goal).map(|(a, b)| a + (b - a) * s).collect()
        })
        .collect();
    JointPath::from_rows(label, kind, &rows).unwrap()
}

fn paths() -> Vec<JointPath> {
    vec![
        joint_path(
            "Task1",
            PathKind::Demonstrated,
            [-0.9, 0.5, 0.1, -1.3, 0.0, 0.9, 0.0],
            [0.8, 0.9, -0.2, -0.8, 0.2, 0.6, 0.3],
        ),
        joint_path(
            "Task2",
            PathKind::Demonstrated,
            [0.7, 0.4, 0.3, -1.5, -0.2, 0.8, 0.0],
            [-0.6, 1.0, -0.1, -0.7, 0.1, 0.5, -0.3],
        ),
        joint_path(
            "Task12",
            PathKind::Synthesized,
            [-0.9, 0.5, 0.1, -1.3, 0.0, 0.9, 0.0],
            [-0.6, 1.0, -0.1, -0.7, 0.1, 0.5, -0.3],
        ),
    ]
}

struct Decoded {
    width: u32,
    height: u32,
    rgb: Vec<u8>,
}

impl Decoded {
    fn count(&self, c: Rgb) -> usize {
        self.rgb.chunks_exact(3).filter(|p| p[0] == c.0 && p[1] == c.1 && p[2] == c.2).count()
    }
    fn non_white(&self) -> usize {
        self.rgb.chunks_exact(3).filter(|p| p != &[255, 255, 255]).count()
    }
}

fn decode(png_bytes: &[u8]) -> Decoded {
    let decoder = png::Decoder::new(std::io::Cursor::new(png_bytes));
    let mut reader = decoder.read_info().expect("a PNG header");
    let mut buf = vec![0; reader.output_buffer_size().expect("a known size")];
    let info = reader.next_frame(&mut buf).expect("one frame");
    assert_eq!(info.color_type, png::ColorType::Rgb);
    buf.truncate(info.buffer_size());
    Decoded { width: info.width, height: info.height, rgb: buf }
}

/// A legend swatch is ~40 × 3 pixels of its colour; a curve across the plot has many more.
const CURVE_PIXELS: usize = 600;

#[test]
fn fig3_has_a_curve_of_each_controllers_colour_on_a_log_axis() {
    let tasks = vec![TaskRuns::new(
        "Task1",
        vec![
            tracking(controller_label(Controller::High), 2.4, 5.6e-5),
            tracking(controller_label(Controller::Low), 2.4, 3.6e-3),
            tracking(controller_label(Controller::LowWithFeedForward), 2.4, 4.2e-4),
        ],
    )];
    let img = decode(&render_controller_comparison(&tasks).unwrap());
    assert_eq!((img.width, img.height), (1300, 560));
    for c in &PALETTE[..3] {
        assert!(img.count(*c) > CURVE_PIXELS, "{c:?}: {} pixels", img.count(*c));
    }
    assert!(img.count(PALETTE[3]) == 0, "a fourth colour with three series");
    // Text (tick labels, titles) is dark grey-to-black antialiased glyphs.
    let dark = img.rgb.chunks_exact(3).filter(|p| p[0] < 80 && p[1] < 80 && p[2] < 80).count();
    assert!(dark > 2000, "{dark} dark pixels: no text?");
}

#[test]
fn the_three_controllers_lie_in_their_decades_from_top_to_bottom() {
    // C_low is ~20x C_high on a log axis: its curve's mean row must be clearly above (smaller y).
    let tasks = vec![TaskRuns::new(
        "Task1",
        vec![
            tracking("C_{high}", 2.4, 5.6e-5),
            tracking("C_{low}", 2.4, 3.6e-3),
            tracking("ff", 2.4, 4.2e-4),
        ],
    )];
    let img = decode(&render_controller_comparison(&tasks).unwrap());
    let mean_row = |c: Rgb| {
        let rows: Vec<usize> = img
            .rgb
            .chunks_exact(3)
            .enumerate()
            .filter(|(_, p)| p[0] == c.0 && p[1] == c.1 && p[2] == c.2)
            .map(|(i, _)| i / img.width as usize)
            .collect();
        rows.iter().sum::<usize>() as f64 / rows.len() as f64
    };
    let (high, low, ff) = (mean_row(PALETTE[0]), mean_row(PALETTE[1]), mean_row(PALETTE[2]));
    assert!(low + 40.0 < ff && ff + 40.0 < high, "rows: C_low {low}, C_low+ff {ff}, C_high {high}");
}

#[test]
fn fig6_has_a_panel_per_task_and_a_curve_per_kappa_in_seconds_or_normalised() {
    let tasks: Vec<TaskRuns> = ["Task12", "Task21"]
        .iter()
        .map(|t| {
            TaskRuns::new(
                *t,
                [1.0, 2.0, 3.0].iter().map(|k| tracking(&format!("κ = {k}"), 2.4 * k, 6e-4)).collect(),
            )
        })
        .collect();
    for axis in [TimeAxis::Seconds, TimeAxis::Normalised] {
        let img = decode(&render_synthesized_tracking(&tasks, axis).unwrap());
        assert_eq!((img.width, img.height), (1300, 80 + 2 * 480));
        for c in &KAPPA[..3] {
            assert!(img.count(*c) > 2 * CURVE_PIXELS, "{axis:?} {c:?}: {} pixels", img.count(*c));
        }
    }
}

#[test]
fn forward_kinematics_of_known_configurations() {
    let model = RobotModel::lwr4plus();
    let stretched =
        JointPath::from_rows("q = 0", PathKind::Demonstrated, &[vec![0.0; 7], vec![0.0; 7]]).unwrap();
    let p = flange_path(&model, &stretched).unwrap();
    assert_eq!(p.len(), 2);
    assert!(p[0][0].abs() < 1e-12 && p[0][1].abs() < 1e-12 && (p[0][2] - 1.1785).abs() < 1e-9, "{:?}", p[0]);
    // Bending A2 by 90° lays the arm above the shoulder (at 0.3105 m) horizontal: 1.1785 − 0.3105 m out.
    let q = vec![0.3, std::f64::consts::FRAC_PI_2, 0.0, 0.0, 0.0, 0.0, 0.0];
    let bent = JointPath::from_rows("A2 90°", PathKind::Demonstrated, &[q.clone(), q.clone()]).unwrap();
    let p = flange_path(&model, &bent).unwrap()[0];
    let f = flange_position(&model, &q);
    assert_eq!(p, [f.x, f.y, f.z]);
    assert!(
        ((p[0] * p[0] + p[1] * p[1]).sqrt() - 0.868).abs() < 1e-9 && (p[2] - 0.3105).abs() < 1e-9,
        "{p:?}"
    );
}

#[test]
fn paths_from_rollouts_and_runs_keep_their_rows() {
    let times: Vec<f64> = (0..=100).map(|k| k as f64 * 0.01).collect();
    let q: Vec<Vec<f64>> =
        times.iter().map(|t| (0..7).map(|j| 0.1 * j as f64 + 0.5 * min_jerk(*t).0).collect()).collect();
    let cmp = primitives::Cmp::fit(
        &times,
        &q,
        &primitives::DmpConfig::default(),
        primitives::Regression::default(),
    )
    .unwrap()
    .0;
    let rollout = cmp.kinematic().rollout(1.0, 0.01).unwrap();
    let path = JointPath::from_rollout("cmp", PathKind::Synthesized, &rollout);
    assert_eq!((path.dof, path.rows()), (7, rollout.len()));
    assert_eq!(&path.q[7..14], rollout.position(1).as_slice());
    let samples = RunSamples {
        dof: 7,
        time: times.clone(),
        q_desired: q.concat(),
        tracking_error: vec![1e-4; 101],
        ..Default::default()
    };
    assert_eq!(JointPath::desired("run", PathKind::Demonstrated, &samples).q, q.concat());
    assert_eq!(Series::tracking_error("run", &samples).values.len(), 101);
}

#[test]
fn figs4_and_5_draw_every_path_in_its_colour_with_start_and_end_markers() {
    let model = RobotModel::lwr4plus();
    let paths = paths();
    let oblique = decode(&render_task_space(&model, &paths, &TaskSpaceView::oblique()).unwrap());
    assert_eq!((oblique.width, oblique.height), (1100, 900));
    let planes = decode(&render_task_space(&model, &paths, &TaskSpaceView::planes()).unwrap());
    assert_eq!((planes.width, planes.height), (3 * 620, 740));
    for img in [&oblique, &planes] {
        for c in [DEMONSTRATED[0], DEMONSTRATED[1], SYNTHESIZED[0]] {
            assert!(img.count(c) > CURVE_PIXELS, "{c:?}: {} pixels", img.count(c));
        }
    }
    // The shadows on the floor of the oblique view.
    assert!(oblique.count(lighten(DEMONSTRATED[0], SHADOW)) > CURVE_PIXELS);
}

#[test]
fn a_path_that_does_not_move_still_renders() {
    let model = RobotModel::lwr4plus();
    let still = JointPath::from_flat("still", PathKind::Demonstrated, 7, vec![0.1; 14]);
    for view in [TaskSpaceView::oblique(), TaskSpaceView::planes()] {
        let img = decode(&render_task_space(&model, std::slice::from_ref(&still), &view).unwrap());
        assert!(img.count(DEMONSTRATED[0]) > 50, "the markers");
    }
    let flat = Series::new("flat", vec![0.0, 1.0], vec![0.0, 0.0]);
    let img = decode(&render_controller_comparison(&[TaskRuns::new("zero", vec![flat])]).unwrap());
    assert!(img.non_white() > 1000);
}

#[test]
fn bad_input_is_an_error_that_names_it() {
    let err = |r: Result<Vec<u8>, FigureError>| r.unwrap_err().to_string();
    assert!(err(render_controller_comparison(&[])).contains("no tasks"));
    assert!(err(render_controller_comparison(&[TaskRuns::new("Task1", vec![])])).contains("'Task1'"));
    let short = Series::new("C_high", vec![0.0, 0.1, 0.2], vec![1.0, 2.0]);
    let e = err(render_controller_comparison(&[TaskRuns::new("Task1", vec![short])]));
    assert!(e.contains("'C_high'") && e.contains("3 time stamps but 2 values"), "{e}");
    let nan = Series::new("κ = 2", vec![0.0, 0.1, 0.2], vec![1.0, f64::NAN, 2.0]);
    let e = err(render_synthesized_tracking(&[TaskRuns::new("Task12", vec![nan])], TimeAxis::Seconds));
    assert!(e.contains("sample 1 is NaN") && e.contains("'κ = 2'"), "{e}");
    let one = Series::new("one", vec![0.0], vec![1.0]);
    assert!(err(render_synthesized_tracking(&[TaskRuns::new("T", vec![one])], TimeAxis::Seconds))
        .contains("1 samples"));
    let instant = Series::new("instant", vec![1.0, 1.0], vec![1.0, 2.0]);
    assert!(err(render_synthesized_tracking(&[TaskRuns::new("T", vec![instant])], TimeAxis::Normalised))
        .contains("positive duration"));

    let model = RobotModel::lwr4plus();
    let six = JointPath::from_flat("six", PathKind::Demonstrated, 6, vec![0.0; 12]);
    let e = err(render_task_space(&model, &[six], &TaskSpaceView::planes()));
    assert!(e.contains("'six'") && e.contains("6 joints per row") && e.contains("has 7"), "{e}");
    let ragged = JointPath::from_flat("ragged", PathKind::Demonstrated, 7, vec![0.0; 15]);
    assert!(err(render_task_space(&model, &[ragged], &TaskSpaceView::planes())).contains("whole rows"));
    let mut nan = paths().remove(0);
    nan.q[7 * 3 + 2] = f64::INFINITY;
    assert!(err(render_task_space(&model, &[nan], &TaskSpaceView::oblique())).contains("sample 3 is inf"));
    assert!(err(render_task_space(&model, &[], &TaskSpaceView::oblique())).contains("no paths"));
    assert!(err(render_task_space(&model, &paths(), &TaskSpaceView::Planes(vec![]))).contains("no planes"));
    let e = JointPath::from_rows("r", PathKind::Synthesized, &[vec![0.0; 7], vec![0.0; 6]])
        .unwrap_err()
        .to_string();
    assert!(e.contains("row 1 has 6 joints, row 0 has 7"), "{e}");
}

#[test]
fn writing_into_a_missing_directory_is_an_error_and_all_four_figures_are_written() {
    let dir = tempfile::tempdir().unwrap();
    let missing = dir.path().join("no/such/dir/fig3.png");
    let tasks = vec![TaskRuns::new("Task1", vec![tracking("C_{high}", 1.0, 1e-4)])];
    let e = controller_comparison(&missing, &tasks).unwrap_err().to_string();
    assert!(e.contains("writing") && e.contains("no/such/dir/fig3.png"), "{e}");

    let figures = PaperFigures {
        demonstrated_runs: tasks.clone(),
        synthesized_runs: vec![TaskRuns::new(
            "Task12",
            vec![tracking("κ = 1", 1.0, 1e-4), tracking("κ = 2", 2.0, 1e-4)],
        )],
        paths: paths(),
        time_axis: TimeAxis::Seconds,
    };
    let out = dir.path().join("report");
    let written = write_paper_figures(&out, &RobotModel::lwr4plus(), &figures).unwrap();
    assert_eq!(written.len(), 4);
    for p in written {
        let img = decode(&std::fs::read(&p).unwrap());
        assert!(img.non_white() > 5000, "{} is nearly blank", p.display());
    }
}
