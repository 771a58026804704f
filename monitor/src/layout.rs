//! The viewer layout (a Rerun blueprint, sent as the default: a layout the user has arranged stays until
//! they reset it): the arm in 3D beside, per joint, a position plot (q, q_d) and a torque plot
//! (commanded, external, feed-forward) in tabs, and the tracking error below.

use rerun::blueprint::{
    Blueprint, BlueprintActivation, ContainerLike, Horizontal, Spatial3DView, Tabs, TextDocumentView,
    TimeSeriesView, Vertical,
};
use rerun::RecordingStream;

use crate::logger::entity;

/// The layout for a robot with these joints.
pub fn blueprint(joint_names: &[String]) -> Blueprint {
    let tabs = |kind: &str, origin: fn(&str) -> String| -> ContainerLike {
        Tabs::new(
            joint_names
                .iter()
                .map(|j| TimeSeriesView::new(format!("{j} {kind}")).with_origin(origin(j)).into())
                .collect::<Vec<ContainerLike>>(),
        )
        .into()
    };
    let plots = Vertical::new([
        tabs("position [rad]", |j| format!("/robot/joints/{j}/position")),
        tabs("torque [N·m]", |j| format!("/robot/joints/{j}/torque")),
        TimeSeriesView::new("tracking error [rad²]").with_origin("/tracking").into(),
    ]);
    let left = Vertical::new([
        Spatial3DView::new("arm").with_origin(format!("/{}", entity::WORLD)).into(),
        TextDocumentView::new("robot").with_origin(format!("/{}", entity::INFO)).into(),
    ])
    .with_row_shares([0.85, 0.15]);
    Blueprint::new(Horizontal::new([left.into(), plots.into()]))
}

/// Send the layout as the application's default (not forced active).
pub fn send(rec: &RecordingStream, joint_names: &[String]) -> rerun::RecordingStreamResult<()> {
    blueprint(joint_names).send(rec, BlueprintActivation { make_active: false, make_default: true })
}
