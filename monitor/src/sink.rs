//! Where the Rerun data goes: a viewer the monitor spawns (the `rerun` binary on PATH, from
//! `pip install rerun-sdk==0.36.3`), a viewer it connects to, or an `.rrd` file.

use std::path::PathBuf;

use rerun::{RecordingStream, RecordingStreamBuilder};

use crate::error::MonitorError;

/// Rerun's application id for everything the monitor logs (the viewer groups recordings by it).
pub const APPLICATION_ID: &str = "reach_monitor";

/// The sink of a recording stream.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Sink {
    /// Spawn a viewer (or use the one already listening on rerun's default port, 9876).
    Spawn,
    /// Stream to a viewer at this gRPC proxy URL (`rerun+http://HOST:PORT/proxy`).
    Connect(String),
    /// Write an `.rrd` file (complete once the monitor stops).
    Save(PathBuf),
}

impl Sink {
    /// The `--connect-viewer` value as a URL: a full `rerun+http(s)://…` URL as given, `HOST:PORT` as
    /// `rerun+http://HOST:PORT/proxy`.
    pub fn connect(addr: &str) -> Result<Self, MonitorError> {
        let addr = addr.trim();
        if addr.starts_with("rerun://")
            || addr.starts_with("rerun+http://")
            || addr.starts_with("rerun+https://")
        {
            return Ok(Self::Connect(addr.to_string()));
        }
        let ok =
            addr.rsplit_once(':').is_some_and(|(host, port)| !host.is_empty() && port.parse::<u16>().is_ok());
        if !ok {
            return Err(MonitorError::Flag(format!(
                "--connect-viewer {addr:?}: expected HOST:PORT (e.g. 127.0.0.1:9876) or a URL like {}",
                rerun::DEFAULT_CONNECT_URL
            )));
        }
        Ok(Self::Connect(format!("rerun+http://{addr}/proxy")))
    }

    /// Open a recording stream to this sink.
    pub fn open(&self) -> Result<RecordingStream, MonitorError> {
        // RERUN=off in the environment would silently disable the stream; the user asked for a sink.
        let builder = RecordingStreamBuilder::new(APPLICATION_ID).enabled(true);
        let (what, result) = match self {
            Self::Spawn => ("spawn".to_string(), builder.spawn()),
            Self::Connect(url) => (format!("connect {url}"), builder.connect_grpc_opts(url.clone())),
            Self::Save(path) => (format!("save {}", path.display()), builder.save(path)),
        };
        result.map_err(|e| {
            let hint = match self {
                Self::Spawn => {
                    " (is the `rerun` viewer on PATH? `pip install rerun-sdk==0.36.3` installs it)"
                }
                _ => "",
            };
            MonitorError::Sink { sink: what, reason: format!("{e}{hint}") }
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn viewer_addresses_become_proxy_urls() {
        assert_eq!(
            Sink::connect("127.0.0.1:9876").unwrap(),
            Sink::Connect("rerun+http://127.0.0.1:9876/proxy".into())
        );
        let url = "rerun+http://10.0.0.2:9000/proxy";
        assert_eq!(Sink::connect(url).unwrap(), Sink::Connect(url.into()));
        for bad in ["", "localhost", ":9876", "host:port", "host:99999"] {
            assert!(Sink::connect(bad).is_err(), "{bad:?}");
        }
    }
}
