//! The database's client: what every other stage uses to reach `reach/db/**` over zenoh.

use std::time::Duration;

use serde::de::DeserializeOwned;
use serde::Serialize;
use zenoh::Session;

use crate::keys::Keys;
use crate::msg::db::{
    self as api, leaf, schema, BuildStatus, CmpRecord, DemonstrationRecord, NewCmp, NewDemonstration, NewRun,
    RunRecord,
};
use crate::query::{get_bytes, get_json, get_json_blocking, QueryError};

/// A handle on the database process.
#[derive(Clone)]
pub struct DbClient {
    session: Session,
    keys: Keys,
    /// Timeout of each query (builds use the job pattern and never wait on one query).
    pub timeout: Duration,
}

impl DbClient {
    pub fn new(session: &Session, keys: &Keys) -> Self {
        Self { session: session.clone(), keys: keys.clone(), timeout: Duration::from_secs(10) }
    }

    fn selector(&self, leaf: &str, params: &[(&str, &str)]) -> String {
        let mut s = self.keys.db(leaf);
        for (i, (k, v)) in params.iter().enumerate() {
            s.push(if i == 0 { '?' } else { ';' });
            s.push_str(k);
            s.push('=');
            s.push_str(v);
        }
        s
    }

    async fn call<Req: Serialize, Resp: DeserializeOwned>(
        &self,
        leaf: &str,
        params: &[(&str, &str)],
        body: Option<(&str, &Req)>,
    ) -> Result<Resp, QueryError> {
        get_json(&self.session, &self.selector(leaf, params), body, self.timeout).await
    }

    pub async fn put_demonstration(
        &self,
        d: NewDemonstration,
        overwrite: bool,
    ) -> Result<DemonstrationRecord, QueryError> {
        let req = api::PutDemonstration { record: d, overwrite };
        self.call(leaf::DEMONSTRATION_PUT, &[], Some((schema::DEMONSTRATION, &req))).await
    }
    pub async fn demonstration(&self, name: &str) -> Result<DemonstrationRecord, QueryError> {
        self.call::<(), _>(leaf::DEMONSTRATION_GET, &[("name", name)], None).await
    }
    pub async fn demonstrations(&self) -> Result<Vec<DemonstrationRecord>, QueryError> {
        let r: api::Demonstrations = self.call::<(), _>(leaf::DEMONSTRATION_LIST, &[], None).await?;
        Ok(r.demonstrations)
    }
    pub async fn delete_demonstration(&self, name: &str) -> Result<api::Deleted, QueryError> {
        self.call::<(), _>(leaf::DEMONSTRATION_DELETE, &[("name", name)], None).await
    }
    pub async fn put_cmp(&self, c: NewCmp, overwrite: bool) -> Result<CmpRecord, QueryError> {
        let req = api::PutCmp { record: c, overwrite };
        self.call(leaf::CMP_PUT, &[], Some((schema::CMP, &req))).await
    }
    pub async fn cmp(&self, name: &str) -> Result<CmpRecord, QueryError> {
        self.call::<(), _>(leaf::CMP_GET, &[("name", name)], None).await
    }
    /// CMPs, optionally only `demonstrated` or `synthesized` ones.
    pub async fn cmps(&self, kind: Option<&str>) -> Result<Vec<CmpRecord>, QueryError> {
        let params: Vec<(&str, &str)> = kind.map(|k| ("kind", k)).into_iter().collect();
        let v: serde_json::Value = self.call::<(), _>(leaf::CMP_LIST, &params, None).await?;
        serde_json::from_value(v["cmps"].clone())
            .map_err(|e| QueryError::Decode { key: self.keys.db(leaf::CMP_LIST), reason: e.to_string() })
    }
    pub async fn delete_cmp(&self, name: &str) -> Result<api::Deleted, QueryError> {
        self.call::<(), _>(leaf::CMP_DELETE, &[("name", name)], None).await
    }
    pub async fn add_run(&self, run: &NewRun) -> Result<RunRecord, QueryError> {
        self.call(leaf::RUN_ADD, &[], Some((schema::RUN, run))).await
    }
    /// A run is starting: open its stream (see [`api::RunBegin`]). Blocking, for the executor's writer
    /// thread (not from a single-threaded async runtime).
    pub fn begin_run_blocking(&self, begin: &api::RunBegin) -> Result<api::RunStream, QueryError> {
        get_json_blocking(
            &self.session,
            &self.keys.db(leaf::RUN_BEGIN),
            Some((schema::RUN_BEGIN, begin)),
            self.timeout,
        )
    }
    /// The next rows of a streamed run; the reply counts the rows the database holds. Blocking, as
    /// [`DbClient::begin_run_blocking`].
    pub fn run_chunk_blocking(&self, chunk: &api::RunChunk) -> Result<api::RunChunkAck, QueryError> {
        get_json_blocking(
            &self.session,
            &self.keys.db(leaf::RUN_CHUNK),
            Some((schema::RUN_CHUNK, chunk)),
            self.timeout,
        )
    }
    /// Store a streamed run at its end (as [`DbClient::add_run`] does) and drop its stream.
    pub async fn finish_run(&self, stream: i64, run: NewRun) -> Result<RunRecord, QueryError> {
        let req = api::FinishRun { stream, run };
        self.call(leaf::RUN_FINISH, &[], Some((schema::RUN_FINISH, &req))).await
    }
    /// The samples of a run the database stored from its stream (its executor was lost before the end).
    pub async fn run_samples(&self, id: i64) -> Result<crate::msg::executor::RunSamples, QueryError> {
        self.call::<(), _>(leaf::RUN_SAMPLES, &[("id", &id.to_string())], None).await
    }
    pub async fn run(&self, id: i64) -> Result<RunRecord, QueryError> {
        self.call::<(), _>(leaf::RUN_GET, &[("id", &id.to_string())], None).await
    }
    /// Runs of a CMP (all runs when `cmp` is None).
    pub async fn runs(&self, cmp: Option<&str>) -> Result<Vec<RunRecord>, QueryError> {
        let params: Vec<(&str, &str)> = cmp.map(|c| ("cmp", c)).into_iter().collect();
        let v: serde_json::Value = self.call::<(), _>(leaf::RUN_LIST, &params, None).await?;
        serde_json::from_value(v["runs"].clone())
            .map_err(|e| QueryError::Decode { key: self.keys.db(leaf::RUN_LIST), reason: e.to_string() })
    }
    /// Start a build; returns at once with the job.
    pub async fn start_build(&self, req: &api::BuildRequest) -> Result<api::BuildJob, QueryError> {
        self.call(leaf::BUILD_START, &[], Some((schema::BUILD_REQUEST, req))).await
    }
    pub async fn build_status(&self, job: i64) -> Result<api::BuildJob, QueryError> {
        self.call::<(), _>(leaf::BUILD_STATUS, &[("job", &job.to_string())], None).await
    }
    /// Start a build and poll its status until it is ready or failed (or `limit` passes).
    pub async fn build_and_wait(
        &self,
        req: &api::BuildRequest,
        limit: Duration,
    ) -> Result<api::BuildJob, QueryError> {
        let job = self.start_build(req).await?.job;
        super::wait_for_job(
            format!("build job {job} to finish"),
            limit,
            &super::NEVER,
            || self.build_status(job),
            |s: &api::BuildJob| s.status != BuildStatus::Building,
            || async {},
        )
        .await
    }
    pub async fn motion_info(&self) -> Result<api::MotionInfo, QueryError> {
        self.call::<(), _>(leaf::MOTION_INFO, &[], None).await
    }
    /// A level's nodes and edges (`None`: the deepest level).
    pub async fn level(&self, level: Option<usize>) -> Result<api::LevelReply, QueryError> {
        let l = level.map(|l| l.to_string()).unwrap_or_else(|| "deepest".into());
        self.call::<(), _>(leaf::MOTION_LEVEL, &[("level", &l)], None).await
    }
    /// The node of a demonstration's first (`start`) or last (`final`) sample at a level.
    pub async fn endpoint(
        &self,
        demonstration: &str,
        end: &str,
        level: usize,
    ) -> Result<api::NodeAt, QueryError> {
        let l = level.to_string();
        self.call::<(), _>(
            leaf::MOTION_ENDPOINT,
            &[("demonstration", demonstration), ("end", end), ("level", &l)],
            None,
        )
        .await
    }
    pub async fn nearest(&self, level: usize, req: &api::NearestRequest) -> Result<api::NodeAt, QueryError> {
        let l = level.to_string();
        self.call(leaf::MOTION_NEAREST, &[("level", &l)], Some((schema::NEAREST_REQUEST, req))).await
    }
    /// The whole motion database in its binary form (`motion_db::MotionDatabase::from_bytes` decodes
    /// it), for a planner that searches it in process.
    pub async fn motion_database_bytes(&self) -> Result<Vec<u8>, QueryError> {
        get_bytes(&self.session, &self.keys.db(leaf::MOTION_DATA), self.timeout).await
    }
}
