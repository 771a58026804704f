//! `reach router`: a zenoh router for stages on several machines — what `zenohd` is without its plugins.
//! Stages connect to it as clients (`--mode client --connect tcp/<host>:7447`) and then reach each other
//! only through it (docs/architecture.md, "Networks").

use protocol::access::{to_zenoh, Credentials, TlsFiles};
use protocol::cli::{CommonArgs, ZenohMode};
use protocol::zenoh::Session;

use crate::error::{Error, Result};

/// The endpoint a router listens on when none is given (the same as `reach up`'s).
pub const DEFAULT_LISTEN: &str = "tcp/127.0.0.1:7447";

/// A running router and the endpoints it listens on.
pub struct Router {
    pub session: Session,
    pub listen: Vec<String>,
}

/// Open a router with `args` (mode forced to router; `--listen` defaults to [`DEFAULT_LISTEN`]). Its
/// admin space (`@/<zid>/router`: who is connected, as what, over which links) is readable, not writable.
///
/// With `access`, the router admits only the identities of those credentials, each held to the access
/// policy on everything it sends (`protocol::access`), and serves `tls/` endpoints with those TLS files;
/// its configuration is then the generated one (`--zenoh-config` is refused: the policy is not mixed
/// with a hand-written file).
pub async fn open(args: &CommonArgs, access: Option<&(Credentials, TlsFiles)>) -> Result<Router> {
    if args.mode == ZenohMode::Client {
        return Err(Error::Usage("reach router is a router; --mode client makes no sense here".into()));
    }
    let mut args = args.clone();
    args.mode = ZenohMode::Router;
    if args.listen.is_empty() {
        args.listen.push(DEFAULT_LISTEN.into());
    }
    let zenoh =
        |what: &str, e: &dyn std::fmt::Display| Error::Zenoh { what: what.into(), reason: e.to_string() };
    let mut config = match access {
        Some((credentials, tls)) => {
            if let Some(file) = &args.zenoh_config {
                return Err(Error::Usage(format!(
                    "--zenoh-config {} with access control: the router's configuration is generated from {} (pass --insecure to use your own file)",
                    file.display(),
                    credentials.dir().display()
                )));
            }
            let keys = args.keys().map_err(|e| zenoh("the key prefix", &e))?;
            let tls = (tls != &TlsFiles::default()).then_some(tls);
            let config = credentials.router_config(&keys, &args.listen, tls);
            to_zenoh(&config).map_err(|e| zenoh("the router's configuration", &e))?
        }
        None => {
            protocol::session::zenoh_config(&args).map_err(|e| zenoh("the router's configuration", &e))?
        }
    };
    config
        .insert_json5("adminspace", r#"{ enabled: true, permissions: { read: true, write: false } }"#)
        .map_err(|e| zenoh("adminspace", &e))?;
    let session = protocol::zenoh::open(config)
        .await
        .map_err(|e| zenoh(&format!("cannot open the router on {}", args.listen.join(", ")), &e))?;
    Ok(Router { session, listen: args.listen })
}
