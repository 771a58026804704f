//! Request/reply over zenoh queryables with JSON bodies, and the error convention every queryable shares:
//! an error is a `reply_err` whose payload is an [`ErrorReply`].

use std::time::Duration;

use serde::{de::DeserializeOwned, Serialize};
use zenoh::query::Query;
use zenoh::Session;

use crate::codec::{decode_json, encode_json, json_encoding};
use crate::msg::{kind, ErrorReply, ERROR_SCHEMA};

/// Why a query did not produce the expected reply. Every one reads as reach's JSON error
/// ([`QueryError::error_reply`]): a stage that is not there is `unavailable`, a stage that is there but
/// does not answer in time (stopped, overloaded) is `timeout` — zenoh's own bare "Timeout" reply never
/// reaches a caller.
#[derive(Debug, thiserror::Error)]
pub enum QueryError {
    /// Nothing serves the key: the query ended without a reply (no queryable matched, or its process went
    /// away).
    #[error("unavailable: no reply on {key} within {timeout:?} (is the component running and reachable?)")]
    NoReply { key: String, timeout: Duration },
    /// A queryable took the query but did not answer within the timeout the caller asked for (its process
    /// is stopped, overloaded or stuck).
    #[error(
        "timeout: {key} did not answer within {timeout:?} (its process is there but not answering: stopped, \
         overloaded or stuck)"
    )]
    Timeout { key: String, timeout: Duration },
    #[error("{key} answered with an error: {reply}")]
    Remote { key: String, reply: ErrorReply },
    #[error("{key} replied with a payload that does not decode: {reason}")]
    Decode { key: String, reason: String },
    #[error("zenoh: {0}")]
    Zenoh(String),
}

impl QueryError {
    /// The remote error, when the queryable answered with one.
    pub fn remote(&self) -> Option<&ErrorReply> {
        match self {
            Self::Remote { reply, .. } => Some(reply),
            _ => None,
        }
    }

    /// The error's kind ([`crate::msg::kind`]): the remote one, `unavailable` when nothing answered,
    /// `timeout` when a stage did not answer in time, `internal` for a reply that does not decode or a
    /// local zenoh failure.
    pub fn kind(&self) -> &str {
        match self {
            Self::NoReply { .. } => kind::UNAVAILABLE,
            Self::Timeout { .. } => kind::TIMEOUT,
            Self::Remote { reply, .. } => &reply.kind,
            Self::Decode { .. } | Self::Zenoh(_) => kind::INTERNAL,
        }
    }

    /// The error as reach's JSON error (what a stage passing it on replies with).
    pub fn error_reply(&self) -> ErrorReply {
        match self {
            Self::Remote { reply, .. } => reply.clone(),
            other => ErrorReply::new(other.kind(), other.to_string()),
        }
    }
}

/// Extra wait beyond a query's timeout before the caller gives up on zenoh itself: zenoh ends every query
/// at its timeout (with a "Timeout" reply), so this only bounds a caller against a zenoh that never does.
const GIVE_UP_AFTER: Duration = Duration::from_secs(1);

/// Send a query to `key` (the selector may carry parameters) with an optional JSON body, and decode the
/// first reply as `Resp`. `timeout` bounds the whole query; long jobs use the job pattern instead.
pub async fn get_json<Req: Serialize, Resp: DeserializeOwned>(
    session: &Session,
    selector: &str,
    body: Option<(&str, &Req)>,
    timeout: Duration,
) -> Result<Resp, QueryError> {
    let mut get = session.get(selector).timeout(timeout);
    if let Some((schema, req)) = body {
        get = get.payload(encode_json(req)).encoding(json_encoding(schema));
    }
    let replies = get.await.map_err(|e| QueryError::Zenoh(e.to_string()))?;
    let first = tokio::time::timeout(timeout + GIVE_UP_AFTER, replies.recv_async()).await;
    match first {
        Ok(reply) => decode_first_reply(selector, reply.ok(), timeout),
        Err(_) => Err(QueryError::Timeout { key: selector.to_string(), timeout }),
    }
}

/// Ask with `ask` again (every 100 ms) while zenoh answers at once with no reply, until `within` has
/// passed: right after the stages start, a stage's queryable may not have reached this process yet (its
/// declaration has not crossed the mesh), and zenoh then ends the query at once with no reply — as the
/// first query of a run or a teach made right after `reach up` or `reach paper` started did. Every other
/// outcome, and "no reply" past `within`, is returned as it is.
pub async fn ask_until_known<T, F, Fut>(within: Duration, mut ask: F) -> Result<T, QueryError>
where
    F: FnMut() -> Fut,
    Fut: std::future::Future<Output = Result<T, QueryError>>,
{
    let deadline = tokio::time::Instant::now() + within;
    loop {
        match ask().await {
            Err(QueryError::NoReply { .. }) if tokio::time::Instant::now() < deadline => {
                tokio::time::sleep(Duration::from_millis(100)).await
            }
            outcome => return outcome,
        }
    }
}

/// [`get_json`] for synchronous callers (control threads); must not be called from a single-threaded
/// async runtime.
pub fn get_json_blocking<Req: Serialize, Resp: DeserializeOwned>(
    session: &Session,
    selector: &str,
    body: Option<(&str, &Req)>,
    timeout: Duration,
) -> Result<Resp, QueryError> {
    use zenoh::Wait;
    let mut get = session.get(selector).timeout(timeout);
    if let Some((schema, req)) = body {
        get = get.payload(encode_json(req)).encoding(json_encoding(schema));
    }
    let replies = get.wait().map_err(|e| QueryError::Zenoh(e.to_string()))?;
    match replies.recv_timeout(timeout + GIVE_UP_AFTER) {
        Ok(Some(reply)) => decode_first_reply(selector, Some(reply), timeout),
        // The channel closed without a reply.
        Err(_) => decode_first_reply(selector, None, timeout),
        Ok(None) => Err(QueryError::Timeout { key: selector.to_string(), timeout }),
    }
}

fn decode_first_reply<Resp: DeserializeOwned>(
    selector: &str,
    reply: Option<zenoh::query::Reply>,
    timeout: Duration,
) -> Result<Resp, QueryError> {
    let key = selector.to_string();
    let Some(reply) = reply else { return Err(QueryError::NoReply { key, timeout }) };
    match reply.result() {
        Ok(sample) => serde_json::from_slice(&sample.payload().to_bytes())
            .map_err(|e| QueryError::Decode { key, reason: e.to_string() }),
        Err(err) => Err(remote_error(key, &err.payload().to_bytes(), timeout)),
    }
}

/// Reply to `query` with `value` as JSON under `schema`.
pub async fn reply_json<T: Serialize>(query: &Query, schema: &str, value: &T) {
    let res = query.reply(query.key_expr().clone(), encode_json(value)).encoding(json_encoding(schema)).await;
    if let Err(e) = res {
        tracing::warn!(key = %query.key_expr(), "could not send reply: {e}");
    }
}

/// Reply to `query` with an error.
pub async fn reply_error(query: &Query, err: &ErrorReply) {
    tracing::debug!(key = %query.key_expr(), "error reply: {err}");
    if let Err(e) = query.reply_err(encode_json(err)).encoding(json_encoding(ERROR_SCHEMA)).await {
        tracing::warn!(key = %query.key_expr(), "could not send error reply: {e}");
    }
}

/// Reply to `query` with `result`: the value as JSON under `schema`, or the error.
pub async fn reply_result<T: Serialize>(query: &Query, schema: &str, result: Result<T, ErrorReply>) {
    match result {
        Ok(v) => reply_json(query, schema, &v).await,
        Err(e) => reply_error(query, &e).await,
    }
}

/// Decode a query's JSON body as `T`; an absent body gives `T::default()`.
pub fn query_body<T: DeserializeOwned + Default>(
    query: &Query,
    type_name: &'static str,
) -> Result<T, ErrorReply> {
    body_from_bytes(query.payload().map(|p| p.to_bytes()).as_deref(), type_name)
}

/// [`query_body`] on the payload's bytes: an absent or empty body gives `T::default()`, anything else must
/// decode as `T` or is a `bad_request` naming the type.
pub fn body_from_bytes<T: DeserializeOwned + Default>(
    bytes: Option<&[u8]>,
    type_name: &'static str,
) -> Result<T, ErrorReply> {
    match bytes {
        None => Ok(T::default()),
        Some([]) => Ok(T::default()),
        Some(b) => decode_json(b, type_name).map_err(|e| ErrorReply::new("bad_request", e.to_string())),
    }
}

/// Send a query to `selector` and return the first reply's raw payload (binary replies).
pub async fn get_bytes(session: &Session, selector: &str, timeout: Duration) -> Result<Vec<u8>, QueryError> {
    let replies =
        session.get(selector).timeout(timeout).await.map_err(|e| QueryError::Zenoh(e.to_string()))?;
    let key = selector.to_string();
    let reply = match tokio::time::timeout(timeout + GIVE_UP_AFTER, replies.recv_async()).await {
        Ok(Ok(reply)) => reply,
        Ok(Err(_)) => return Err(QueryError::NoReply { key, timeout }),
        Err(_) => return Err(QueryError::Timeout { key, timeout }),
    };
    match reply.result() {
        Ok(sample) => Ok(sample.payload().to_bytes().into_owned()),
        Err(err) => Err(remote_error(key, &err.payload().to_bytes(), timeout)),
    }
}

/// What zenoh itself replies when a query's timeout passes before the queryable answered (its session
/// and its routers both use these bytes, with no reach error schema).
const ZENOH_TIMEOUT_PAYLOAD: &[u8] = b"Timeout";

/// An error reply's payload as a [`QueryError`]: a reach [`ErrorReply`] is [`QueryError::Remote`], zenoh's
/// own timeout is [`QueryError::Timeout`], any other payload is kept as text with kind `unknown`.
fn remote_error(key: String, bytes: &[u8], timeout: Duration) -> QueryError {
    if let Ok(reply) = serde_json::from_slice::<ErrorReply>(bytes) {
        return QueryError::Remote { key, reply };
    }
    if bytes == ZENOH_TIMEOUT_PAYLOAD {
        return QueryError::Timeout { key, timeout };
    }
    QueryError::Remote { key, reply: ErrorReply::new("unknown", String::from_utf8_lossy(bytes).into_owned()) }
}
