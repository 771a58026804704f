//! `planner run`: serves `reach/planner/plan`. Body `reach/PlanRequest` (JSON) or selector parameters
//! `from=start:<demo>|final:<demo>|q:<q1>,…;to=…;kappa=1;level=auto|<n>;all_kappas=false;name=…;store=true`.
//! Reply `reach/PlanReply`: the plan (path, level, log-probability, demonstrations and switches, the
//! sequence of eq. 19, the fitted CMP) and the stored CMP's revision.
//!
//! The motion database is loaded from the database process once per build (its id from `motion/info`)
//! and kept in memory, with each demonstration's samples (the database's own sampling of its CMP, at the
//! build's Δ and every κ of the build): its exact first and last samples, and the samples the synthesis
//! from demonstration segments takes. A plan costs one search, the sequence and two DMP fits.

use std::sync::Arc;
use std::time::{Duration, Instant};

use motion_db::sampling::sample_cmp;
use motion_db::MotionDatabase;
use primitives::Cmp;
use protocol::client::DbClient;
use protocol::msg::db::{NewCmp, Provenance};
use protocol::msg::planner::{schema, Endpoint, LevelChoice, PlanReply, PlanRequest, Synthesis};
use protocol::msg::robot::RobotInfo;
use protocol::msg::ErrorReply;
use protocol::query::{get_json, reply_result, QueryError};
use protocol::session::declare_alive;
use protocol::zenoh::query::Parameters;
use protocol::zenoh::Session;
use protocol::Keys;

use crate::plan::Planner;

struct Loaded {
    build: i64,
    planner: Planner,
}

struct State {
    session: Session,
    keys: Keys,
    db: DbClient,
    synthesis: Synthesis,
    loaded: tokio::sync::Mutex<Option<Loaded>>,
}

fn err(kind: &str, e: impl std::fmt::Display) -> ErrorReply {
    ErrorReply::new(kind, e.to_string())
}

fn db_error(what: &str, e: QueryError) -> ErrorReply {
    match e.remote() {
        Some(r) if r.kind == "unavailable" => {
            ErrorReply::new("unavailable", format!("{what}: {} (build it: reach/db/build/start)", r.error))
        }
        Some(r) => ErrorReply::new(&r.kind, format!("{what}: {}", r.error)),
        None => ErrorReply::new("unavailable", format!("{what}: {e}")),
    }
}

/// A request from a query's JSON body.
pub fn request_from_body(bytes: &[u8]) -> Result<PlanRequest, ErrorReply> {
    protocol::codec::decode_json::<PlanRequest>(bytes, "PlanRequest")
        .map_err(|e| ErrorReply::new("bad_request", e.to_string()))
}

/// A request from the selector parameters (when there is no body).
pub fn request_from_parameters(p: &Parameters<'_>) -> Result<PlanRequest, ErrorReply> {
    let bad = |m: String| ErrorReply::new("bad_request", m);
    let endpoint = |name: &str| -> Result<Endpoint, ErrorReply> {
        let v = p.get(name).ok_or_else(|| {
            bad(format!("missing `{name}`: give a body reach/PlanRequest or ?from=start:<demo>;to=final:<demo>;kappa=1"))
        })?;
        Endpoint::parse(v).map_err(bad)
    };
    let number = |name: &str, default: f64| -> Result<f64, ErrorReply> {
        p.get(name)
            .map_or(Ok(default), |v| v.parse().map_err(|_| bad(format!("{name} = {v:?} is not a number"))))
    };
    let flag = |name: &str, default: bool| {
        matches!(p.get(name), Some("true" | "1")) || (default && p.get(name).is_none())
    };
    Ok(PlanRequest {
        from: endpoint("from")?,
        to: endpoint("to")?,
        kappa: number("kappa", 1.0)?,
        level: p.get("level").map_or(Ok(LevelChoice::Auto), |v| LevelChoice::parse(v).map_err(bad))?,
        all_kappas: flag("all_kappas", false),
        name: p.get("name").map(str::to_string),
        store: flag("store", true),
    })
}

impl State {
    /// The planner for the newest build, loading it if the build changed.
    async fn ensure_loaded(&self, slot: &mut Option<Loaded>) -> Result<f64, ErrorReply> {
        let info = self.db.motion_info().await.map_err(|e| db_error("the motion database", e))?;
        if slot.as_ref().is_some_and(|l| l.build == info.id) {
            return Ok(0.0);
        }
        let t = Instant::now();
        let bytes =
            self.db.motion_database_bytes().await.map_err(|e| db_error("loading the motion database", e))?;
        let db = MotionDatabase::from_bytes(&bytes).map_err(|e| err("internal", e))?;
        let mut demonstrations = Vec::with_capacity(info.demonstrations.len());
        for name in &info.demonstrations {
            let rec = self.db.cmp(name).await.map_err(|e| db_error("loading a demonstration's CMP", e))?;
            let cmp = Cmp::from_json(&rec.body.to_string()).map_err(|e| err("internal", e))?;
            let d = sample_cmp(name, &cmp, db.parameters().sampling_interval_s, db.time_scales())
                .map_err(|e| err("internal", e))?;
            demonstrations.push(d);
        }
        let limits =
            get_json::<(), RobotInfo>(&self.session, &self.keys.info(), None, Duration::from_millis(500))
                .await
                .ok()
                .map(|i| i.limits.iter().map(|l| (l.lower, l.upper)).collect());
        tracing::info!(
            "loaded motion database build {} ({} levels, {} samples)",
            info.id,
            db.level_count(),
            db.sample_count()
        );
        let mut planner = Planner::new(db, demonstrations, limits);
        planner.synthesis = self.synthesis;
        if let Some(why) = planner.samples_unavailable() {
            tracing::warn!("build {}: no synthesis from demonstration segments: {why}", info.id);
        }
        *slot = Some(Loaded { build: info.id, planner });
        Ok(t.elapsed().as_secs_f64() * 1e3)
    }

    async fn plan(self: &Arc<Self>, req: PlanRequest) -> Result<PlanReply, ErrorReply> {
        let mut guard = self.loaded.lock().await;
        let load_ms = self.ensure_loaded(&mut guard).await?;
        let loaded = guard.as_mut().expect("loaded");
        let t = Instant::now();
        let plan =
            tokio::task::block_in_place(|| loaded.planner.plan(&req)).map_err(|e| err(e.kind(), &e))?;
        let plan_ms = t.elapsed().as_secs_f64() * 1e3;
        let (build, limits_checked) = (loaded.build, loaded.planner.limits.is_some());
        drop(guard);
        let t = Instant::now();
        let revision = if req.store {
            let time_scales = plan.synthesized.torque_fits.iter().map(|(k, _)| *k).collect();
            let rec = self
                .db
                .put_cmp(
                    NewCmp {
                        name: plan.name.clone(),
                        provenance: Provenance::Synthesized {
                            path: plan.path.iter().map(|n| serde_json::json!(n.id)).collect(),
                            level: plan.level as u32,
                            from: serde_json::to_value(&req.from).expect("serialises"),
                            to: serde_json::to_value(&req.to).expect("serialises"),
                        },
                        body: plan.synthesized.cmp.clone(),
                        time_scales,
                        fit_report: serde_json::json!({
                            "kinematic": plan.synthesized.kinematic_fit,
                            "torque": plan.synthesized.torque_fits,
                            "build": build,
                            "log_probability": plan.log_probability,
                        }),
                    },
                    true,
                )
                .await
                .map_err(|e| db_error("storing the new CMP", e))?;
            Some(rec.revision)
        } else {
            None
        };
        Ok(PlanReply {
            plan,
            build,
            revision,
            limits_checked,
            load_ms,
            plan_ms,
            store_ms: t.elapsed().as_secs_f64() * 1e3,
        })
    }
}

/// Serve `reach/planner/plan` until `shutdown` resolves, synthesizing with `synthesis`.
pub async fn serve(
    session: Session,
    keys: Keys,
    synthesis: Synthesis,
    shutdown: impl std::future::Future<Output = ()>,
) -> anyhow::Result<()> {
    let state = Arc::new(State {
        db: DbClient::new(&session, &keys),
        synthesis,
        session: session.clone(),
        keys: keys.clone(),
        loaded: tokio::sync::Mutex::new(None),
    });
    let key = keys.planner_plan();
    let queryable =
        session.declare_queryable(&key).await.map_err(|e| anyhow::anyhow!("declare {key}: {e}"))?;
    let _alive = declare_alive(&session, &keys, "planner", "main").await?;
    tracing::info!("planner serving {key} (synthesis: {})", synthesis.label());
    let task = tokio::spawn(async move {
        while let Ok(query) = queryable.recv_async().await {
            let state = state.clone();
            tokio::spawn(async move {
                let req = match query.payload() {
                    Some(p) if !p.is_empty() => request_from_body(&p.to_bytes()),
                    _ => request_from_parameters(query.parameters()),
                };
                let result = match req {
                    Ok(req) => state.plan(req).await,
                    Err(e) => Err(e),
                };
                reply_result(&query, schema::PLAN_REPLY, result).await;
            });
        }
    });
    shutdown.await;
    task.abort();
    Ok(())
}
