//! Who may do what on reach's keys, and the zenoh configuration that makes every session enforce it.
//!
//! Every process of a deployment has an [`Identity`], authenticated with zenoh's user/password
//! authentication (`transport/auth/usrpwd`), and every session of a stage enforces zenoh's
//! `access_control` on what enters it (ingress): a message from a neighbour passes only if that
//! neighbour's identity may send it ([`rights`]), everything else is dropped (`default_permission:
//! deny`). One table, here, is the policy of the launcher, its tests and `docs/security.md`.
//!
//! How a session knows who is at the other end of a link (zenoh's ACL subjects):
//! - a link the session *accepted*: by the username the opener authenticated with (its password checked
//!   against the session's dictionary file; no valid password, no link);
//! - a link the session *opened* (zenoh's user/password authentication is one-way: the opener learns no
//!   username): by the zenoh id of the peer, which the launcher fixes per identity ([`Credentials`]). A
//!   stage opens links only to the endpoints it is given (gossip and multicast scouting off), and only
//!   stages (never an observer or operator) are in a stage's dictionary, so nothing outside the
//!   deployment can claim a stage's id on a link to a stage.
//!
//! Files (under `<data-dir>/access/`, directory 0700, files 0600): `credentials.json` (a random password
//! and zenoh id per identity, from the OS RNG, created once and reused), `stages.users` and
//! `attach.users` (zenoh's dictionary files: the stages; the stages, operators and observers),
//! `<identity>.json5` (each stage's session), `observer.json5` and `operator.json5` (client configs
//! for people and scripts, written by the launcher once it knows where it listens).

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use serde_json::{json, Value};

use crate::error::ProtocolError;
use crate::keys::Keys;
use crate::msg::db::leaf as db;
use crate::msg::{executor, human, learner, teach};

/// The identities of a deployment: one per stage process, the launcher's own session, and the two
/// kinds of people (or scripts) who attach from outside.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Identity {
    /// The simulated robot (`plant-sim run`; the KUKA controller behind FRI too).
    PlantSim,
    /// The FRI bridge, serving the robot keys for a (real or simulated) KRC.
    FriBridge,
    Database,
    /// The simulated human demonstrator (`plant-sim human`).
    Human,
    TeachRecorder,
    Executor,
    TorqueLearner,
    Planner,
    /// The session of `reach up` / `reach paper` itself: it drives the experiment.
    Launcher,
    /// The Rerun monitor the launcher starts: an observer with a liveliness token.
    Monitor,
    /// A person who may start runs, learning, plans, builds and teaching, and edit the database; never
    /// the robot's mode, commands or disturbances.
    Operator,
    /// Anyone who only watches: subscribe, liveliness, read-only queries.
    Observer,
}

impl Identity {
    pub const ALL: [Identity; 12] = [
        Identity::PlantSim,
        Identity::FriBridge,
        Identity::Database,
        Identity::Human,
        Identity::TeachRecorder,
        Identity::Executor,
        Identity::TorqueLearner,
        Identity::Planner,
        Identity::Launcher,
        Identity::Monitor,
        Identity::Operator,
        Identity::Observer,
    ];

    /// The username (also the stage name of the launcher and the liveliness component of a stage).
    pub fn user(self) -> &'static str {
        match self {
            Identity::PlantSim => "plant-sim",
            Identity::FriBridge => "fri-bridge",
            Identity::Database => "database",
            Identity::Human => "human",
            Identity::TeachRecorder => "teach-recorder",
            Identity::Executor => "executor",
            Identity::TorqueLearner => "torque-learner",
            Identity::Planner => "planner",
            Identity::Launcher => "launcher",
            Identity::Monitor => "monitor",
            Identity::Operator => "operator",
            Identity::Observer => "observer",
        }
    }

    /// The identity of a username.
    pub fn from_user(user: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|i| i.user() == user)
    }

    /// A process the launcher starts (or the launcher itself): it has a fixed zenoh id and is in every
    /// stage's dictionary. Operators and observers are neither: they attach to the launcher or router.
    pub fn is_stage(self) -> bool {
        !matches!(self, Identity::Operator | Identity::Observer)
    }
}

/// What one identity may send into a session, besides what everyone may ([`read_only`]): each entry a
/// key expression that zenoh's ACL matches by inclusion.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct Rights {
    /// `put` (publications).
    pub put: Vec<String>,
    /// `query`, with or without a body (zenoh's ACL cannot see a body: a key here may mutate).
    pub query: Vec<String>,
    /// `declare_queryable` and `reply`: the key space this identity serves.
    pub serve: Vec<String>,
    /// `liveliness_token`.
    pub tokens: Vec<String>,
}

/// The queries every identity may make: those whose queryable only reads, with or without a body
/// (the robot's info; the status of the executor, learner, teach recorder and human; the database's
/// gets, lists, build status and motion database). The robot's `mode` is not among them: its body
/// switches the robot, so observers read the mode from the state stream (`RobotState.mode`,
/// `hold_reason` and the command counters) instead.
pub fn read_only(keys: &Keys) -> Vec<String> {
    let mut q = vec![
        keys.info(),
        keys.executor(executor::leaf::STATUS),
        keys.learner(learner::leaf::STATUS),
        keys.teach(teach::leaf::STATUS),
        keys.human(human::leaf::STATUS),
    ];
    for leaf in [
        db::DEMONSTRATION_GET,
        db::DEMONSTRATION_LIST,
        db::CMP_GET,
        db::CMP_LIST,
        db::RUN_GET,
        db::RUN_LIST,
        db::RUN_SAMPLES,
        db::BUILD_STATUS,
        db::BUILD_LIST,
        "motion/**",
    ] {
        q.push(keys.db(leaf));
    }
    q
}

/// The queries that change something, for those who drive the experiment (the operator, the launcher):
/// every database request, runs, learning, plans, teaching and the simulated human's guidance.
fn drive(keys: &Keys) -> Vec<String> {
    vec![
        keys.db("**"),
        keys.executor("**"),
        keys.learner("**"),
        keys.planner_plan(),
        keys.teach("**"),
        keys.human("**"),
    ]
}

/// What `identity` may send (beyond [`read_only`] queries, subscriptions and liveliness reads).
pub fn rights(identity: Identity, keys: &Keys) -> Rights {
    let alive = |c: &str| vec![format!("{}/alive/{c}/**", keys.prefix())];
    let robot_served = vec![keys.info(), keys.mode()];
    match identity {
        Identity::PlantSim | Identity::FriBridge => Rights {
            put: vec![keys.state(), keys.dynamics()],
            query: vec![],
            serve: robot_served,
            tokens: alive(identity.user()),
        },
        Identity::Database => Rights {
            put: vec![keys.db(db::BUILD_PROGRESS)],
            query: vec![],
            serve: vec![keys.db("**")],
            tokens: alive("database"),
        },
        // The human pushes the arm and, in lockstep, steps the robot's clock (a `step` command, no
        // setpoint) while it guides: it puts on the command key too.
        Identity::Human => Rights {
            put: vec![keys.command(), keys.disturbance()],
            query: vec![],
            serve: vec![keys.human("**")],
            tokens: alive("human"),
        },
        Identity::TeachRecorder => Rights {
            put: vec![],
            query: vec![keys.mode(), keys.db(db::DEMONSTRATION_PUT), keys.db(db::CMP_PUT)],
            serve: vec![keys.teach("**")],
            tokens: alive("teach-recorder"),
        },
        // The one commander of the robot; a run's `push` is a disturbance pulse (simulation).
        Identity::Executor => Rights {
            put: vec![keys.command(), keys.disturbance(), keys.executor(executor::leaf::TRACKING)],
            query: vec![
                keys.mode(),
                keys.db(db::RUN_ADD),
                keys.db(db::RUN_BEGIN),
                keys.db(db::RUN_CHUNK),
                keys.db(db::RUN_FINISH),
            ],
            serve: vec![keys.executor("**")],
            tokens: alive("executor"),
        },
        Identity::TorqueLearner => Rights {
            put: vec![],
            query: vec![
                keys.executor(executor::leaf::RUN),
                keys.executor(executor::leaf::CANCEL),
                keys.db(db::CMP_PUT),
            ],
            serve: vec![keys.learner("**")],
            tokens: alive("torque-learner"),
        },
        Identity::Planner => Rights {
            put: vec![],
            query: vec![keys.db(db::CMP_PUT)],
            serve: vec![keys.planner_plan()],
            tokens: alive("planner"),
        },
        // `reach paper` puts the simulated arm at each movement's start before teaching it (the mode
        // query's `reset`): the one mode query besides the executor's and the recorder's.
        Identity::Launcher => Rights {
            put: vec![],
            query: [drive(keys), vec![keys.mode()]].concat(),
            serve: vec![],
            tokens: vec![],
        },
        Identity::Operator => Rights { put: vec![], query: drive(keys), serve: vec![], tokens: vec![] },
        Identity::Monitor | Identity::Observer => {
            Rights { put: vec![], query: vec![], serve: vec![], tokens: alive("monitor") }
        }
    }
}

/// The password and zenoh id of every identity of one data directory.
#[derive(Clone, PartialEq, Eq)]
pub struct Credentials {
    dir: PathBuf,
    entries: BTreeMap<Identity, Entry>,
}

#[derive(Clone, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
struct Entry {
    password: String,
    zid: String,
}

impl std::fmt::Debug for Credentials {
    /// Never prints a password.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Credentials").field("dir", &self.dir).finish_non_exhaustive()
    }
}

fn io(what: &str, path: &Path, e: std::io::Error) -> ProtocolError {
    ProtocolError::Config(format!("{what} {}: {e}", path.display()))
}

/// `n` bytes from the operating system's random number generator, as lowercase hex.
fn random_hex(n: usize) -> Result<String, ProtocolError> {
    use rand::TryRngCore;
    let mut bytes = vec![0u8; n];
    rand::rngs::OsRng
        .try_fill_bytes(&mut bytes)
        .map_err(|e| ProtocolError::Config(format!("the OS random number generator failed: {e}")))?;
    Ok(bytes.iter().map(|b| format!("{b:02x}")).collect())
}

/// A zenoh id: 16 random bytes in lowercase hex, without a leading zero (zenoh refuses one).
fn random_zid() -> Result<String, ProtocolError> {
    let mut zid = random_hex(16)?;
    if zid.starts_with('0') {
        zid.replace_range(0..1, "1");
    }
    Ok(zid)
}

/// Write `text` to `path`, readable and writable by its owner only (0600 on Unix), replacing it.
pub fn write_private(path: &Path, text: &str) -> Result<(), ProtocolError> {
    use std::io::Write;
    let mut options = std::fs::OpenOptions::new();
    options.write(true).create(true).truncate(true);
    #[cfg(unix)]
    {
        use std::os::unix::fs::OpenOptionsExt;
        options.mode(0o600);
    }
    let mut f = options.open(path).map_err(|e| io("cannot write", path, e))?;
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        f.set_permissions(std::fs::Permissions::from_mode(0o600))
            .map_err(|e| io("cannot restrict", path, e))?;
    }
    f.write_all(text.as_bytes()).map_err(|e| io("cannot write", path, e))
}

/// Where the TLS files of a deployment are (PEM): the CA that signed the router's certificate, and the
/// router's certificate and key (on the router's machine).
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct TlsFiles {
    /// The CA certificate clients check the router's certificate against (and, with `mtls`, the router
    /// checks the clients' against).
    pub root_ca: Option<PathBuf>,
    /// The router's certificate and private key (listening side).
    pub listen_certificate: Option<PathBuf>,
    pub listen_private_key: Option<PathBuf>,
    /// A client's certificate and private key (mutual TLS).
    pub connect_certificate: Option<PathBuf>,
    pub connect_private_key: Option<PathBuf>,
    /// The router asks every client for a certificate signed by `root_ca`.
    pub mtls: bool,
}

impl TlsFiles {
    fn config(&self) -> Value {
        let path = |p: &Option<PathBuf>| p.as_ref().map(|p| Value::String(p.display().to_string()));
        let mut tls = serde_json::Map::new();
        for (k, v) in [
            ("root_ca_certificate", path(&self.root_ca)),
            ("listen_certificate", path(&self.listen_certificate)),
            ("listen_private_key", path(&self.listen_private_key)),
            ("connect_certificate", path(&self.connect_certificate)),
            ("connect_private_key", path(&self.connect_private_key)),
        ] {
            if let Some(v) = v {
                tls.insert(k.into(), v);
            }
        }
        if self.mtls {
            tls.insert("enable_mtls".into(), Value::Bool(true));
        }
        Value::Object(tls)
    }
}

impl Credentials {
    /// `<data-dir>/access/`.
    pub fn dir_of(data_dir: &Path) -> PathBuf {
        data_dir.join("access")
    }

    /// The credentials of `data_dir`: those in `<data-dir>/access/credentials.json` when it exists
    /// (identities missing from it are added), new ones otherwise. The directory is made 0700 and the
    /// dictionary files are rewritten from the credentials.
    pub fn load_or_create(data_dir: &Path) -> Result<Self, ProtocolError> {
        let dir = Self::dir_of(data_dir);
        std::fs::create_dir_all(&dir).map_err(|e| io("cannot create", &dir, e))?;
        #[cfg(unix)]
        {
            use std::os::unix::fs::PermissionsExt;
            std::fs::set_permissions(&dir, std::fs::Permissions::from_mode(0o700))
                .map_err(|e| io("cannot restrict", &dir, e))?;
        }
        let file = dir.join("credentials.json");
        let mut stored: BTreeMap<String, Entry> = match std::fs::read_to_string(&file) {
            Ok(text) => serde_json::from_str(&text).map_err(|e| {
                ProtocolError::Config(format!(
                    "{} is not reach's credentials file ({e}); move it away to generate new credentials",
                    file.display()
                ))
            })?,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => BTreeMap::new(),
            Err(e) => return Err(io("cannot read", &file, e)),
        };
        let mut changed = false;
        let mut entries = BTreeMap::new();
        for id in Identity::ALL {
            let entry = match stored.remove(id.user()) {
                Some(e) => {
                    let hex = |s: &str| !s.is_empty() && s.chars().all(|c| c.is_ascii_hexdigit());
                    if !hex(&e.password) || !hex(&e.zid) || e.zid.len() > 32 || e.zid.starts_with('0') {
                        return Err(ProtocolError::Config(format!(
                            "{}: the entry of {} is malformed (password and zid must be lowercase hex); move the file away to generate new credentials",
                            file.display(),
                            id.user()
                        )));
                    }
                    e
                }
                None => {
                    changed = true;
                    Entry { password: random_hex(32)?, zid: random_zid()? }
                }
            };
            entries.insert(id, entry);
        }
        let credentials = Self { dir, entries };
        if changed {
            let all: BTreeMap<&str, &Entry> =
                credentials.entries.iter().map(|(i, e)| (i.user(), e)).collect();
            let text = serde_json::to_string_pretty(&all).expect("strings serialise");
            write_private(&file, &text)?;
        }
        credentials.write_dictionaries()?;
        Ok(credentials)
    }

    fn write_dictionaries(&self) -> Result<(), ProtocolError> {
        let lines = |keep: &dyn Fn(Identity) -> bool| -> String {
            self.entries
                .iter()
                .filter(|(i, _)| keep(**i))
                .map(|(i, e)| format!("{}:{}\n", i.user(), e.password))
                .collect()
        };
        write_private(&self.stage_dictionary(), &lines(&|i| i.is_stage()))?;
        write_private(&self.attach_dictionary(), &lines(&|_| true))
    }

    /// `<data-dir>/access/`.
    pub fn dir(&self) -> &Path {
        &self.dir
    }

    /// The dictionary of a stage's listener: the stages (and the launcher and its monitor) only.
    pub fn stage_dictionary(&self) -> PathBuf {
        self.dir.join("stages.users")
    }

    /// The dictionary of the session people attach to (the launcher's, or the router): every identity.
    pub fn attach_dictionary(&self) -> PathBuf {
        self.dir.join("attach.users")
    }

    /// The zenoh id the launcher gives `identity`'s session.
    pub fn zid(&self, identity: Identity) -> &str {
        &self.entries[&identity].zid
    }

    fn usrpwd(&self, identity: Identity, dictionary: Option<PathBuf>) -> Value {
        let mut u = json!({ "user": identity.user(), "password": self.entries[&identity].password });
        if let Some(d) = dictionary {
            u["dictionary_file"] = Value::String(d.display().to_string());
        }
        u
    }

    /// The zenoh configuration of `identity`'s session in the loopback mesh (a peer: its listen and
    /// connect endpoints are given as flags on top): its zenoh id, its credentials, the dictionary of
    /// those who may connect to it, no scouting, and the access control of [`access_control`] with
    /// every identity recognised by username (links it accepts) and, in a stage's session, every stage
    /// by zenoh id (links it opens).
    ///
    /// The launcher's session, where people attach, recognises nobody by zenoh id: it opens no link, so
    /// it needs none, and a zenoh id is no secret (every reply names its replier's), so an observer
    /// that took a stage's id would otherwise be granted that stage's rights there. A stage's listener
    /// admits only stages, whose ids are theirs to claim anyway.
    pub fn mesh_config(&self, keys: &Keys, identity: Identity) -> Value {
        let launcher = identity == Identity::Launcher;
        let dictionary = if launcher { self.attach_dictionary() } else { self.stage_dictionary() };
        json!({
            "id": self.zid(identity),
            "mode": "peer",
            "scouting": { "multicast": { "enabled": false }, "gossip": { "enabled": false } },
            "transport": { "auth": { "usrpwd": self.usrpwd(identity, Some(dictionary)) } },
            "access_control": access_control(keys, |i| {
                let mut s = vec![json!({ "id": format!("{}-user", i.user()), "usernames": [i.user()] })];
                if i.is_stage() && !launcher {
                    s.push(json!({ "id": format!("{}-zid", i.user()), "zids": [self.zid(i)] }));
                }
                s
            }),
        })
    }

    /// A client of the session at `connect` (the launcher's listener, or the router) as `identity`:
    /// what `observer.json5` and `operator.json5` hold, and every stage's session behind a router.
    /// The session it attaches to enforces the policy on everything it sends.
    pub fn client_config(&self, identity: Identity, connect: &[String], tls: Option<&TlsFiles>) -> Value {
        let mut c = json!({
            "mode": "client",
            "connect": { "endpoints": connect },
            "scouting": { "multicast": { "enabled": false } },
            "transport": { "auth": { "usrpwd": self.usrpwd(identity, None) } },
        });
        if identity.is_stage() {
            c["id"] = Value::String(self.zid(identity).to_string());
        }
        if let Some(tls) = tls {
            c["transport"]["link"] = json!({ "tls": tls.config() });
        }
        c
    }

    /// The router every stage is a client of (`reach router`): listening on `listen`, every identity in
    /// its dictionary, every link it accepts recognised by username and held to [`access_control`].
    /// With `tls`, its certificate and key (and mutual TLS).
    pub fn router_config(&self, keys: &Keys, listen: &[String], tls: Option<&TlsFiles>) -> Value {
        let mut c = json!({
            "mode": "router",
            "listen": { "endpoints": listen },
            "scouting": { "multicast": { "enabled": false }, "gossip": { "enabled": false } },
            "transport": { "auth": { "usrpwd": { "dictionary_file": self.attach_dictionary().display().to_string() } } },
            "access_control": access_control(keys, |i| {
                vec![json!({ "id": format!("{}-user", i.user()), "usernames": [i.user()] })]
            }),
        });
        if let Some(tls) = tls {
            c["transport"]["link"] = json!({ "tls": tls.config() });
        }
        c
    }

    /// Write `config` as `<access>/<name>.json5` (0600: it holds a password) and return its path.
    pub fn write_config(&self, name: &str, config: &Value) -> Result<PathBuf, ProtocolError> {
        let path = self.dir.join(format!("{name}.json5"));
        write_private(&path, &serde_json::to_string_pretty(config).expect("JSON serialises"))?;
        Ok(path)
    }
}

/// zenoh's `access_control` section: default deny; for every identity a policy binding the subjects
/// `subjects(identity)` to the rules of [`rights`] and [`read_only`], all checked where a message
/// enters the session (ingress).
///
/// zenoh enforces a `deny` default on both flows, so every policy also lets the session send anything
/// to that neighbour (egress): what a neighbour may send is decided where it enters, once, and a
/// session sends only to neighbours that authenticated (a link with no subject gets nothing).
pub fn access_control(keys: &Keys, subjects: impl Fn(Identity) -> Vec<Value>) -> Value {
    let ingress = json!(["ingress"]);
    let mut rules = vec![
        json!({
            "id": "read",
            "messages": ["declare_subscriber", "declare_liveliness_subscriber", "liveliness_query"],
            "flows": ingress,
            "permission": "allow",
            "key_exprs": [keys.everything()],
        }),
        json!({
            "id": "send",
            "messages": [
                "put", "delete", "declare_subscriber", "query", "declare_queryable", "reply",
                "liveliness_token", "declare_liveliness_subscriber", "liveliness_query",
            ],
            "flows": ["egress"],
            "permission": "allow",
            "key_exprs": ["**"],
        }),
    ];
    let mut all_subjects = vec![];
    let mut policies = vec![];
    for identity in Identity::ALL {
        let r = rights(identity, keys);
        let name = identity.user();
        let query = [read_only(keys), r.query].concat();
        let mut ids = vec![Value::String("read".into()), Value::String("send".into())];
        for (leaf, messages, exprs) in [
            ("put", json!(["put"]), r.put),
            ("query", json!(["query"]), query),
            ("serve", json!(["declare_queryable", "reply"]), r.serve),
            ("token", json!(["liveliness_token"]), r.tokens),
        ] {
            if exprs.is_empty() {
                continue;
            }
            let id = format!("{name}-{leaf}");
            rules.push(json!({
                "id": id, "messages": messages, "flows": ingress, "permission": "allow", "key_exprs": exprs,
            }));
            ids.push(Value::String(id));
        }
        let s = subjects(identity);
        let subject_ids: Vec<Value> = s.iter().map(|s| s["id"].clone()).collect();
        all_subjects.extend(s);
        policies.push(json!({ "id": name, "rules": ids, "subjects": subject_ids }));
    }
    json!({
        "enabled": true,
        "default_permission": "deny",
        "rules": rules,
        "subjects": all_subjects,
        "policies": policies,
    })
}

/// A zenoh [`Config`](zenoh::Config) from one of the JSON values above.
pub fn to_zenoh(config: &Value) -> Result<zenoh::Config, ProtocolError> {
    zenoh::Config::from_json5(&config.to_string())
        .map_err(|e| ProtocolError::Config(format!("the generated access configuration: {e}")))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn credentials_are_private_random_and_reused() {
        let data = tempfile::tempdir().unwrap();
        let a = Credentials::load_or_create(data.path()).unwrap();
        let b = Credentials::load_or_create(data.path()).unwrap();
        assert_eq!(a, b, "the second start reuses the first's credentials");
        let other = tempfile::tempdir().unwrap();
        let c = Credentials::load_or_create(other.path()).unwrap();
        for id in Identity::ALL {
            assert_ne!(a.entries[&id].password, c.entries[&id].password, "{id:?}");
            assert_eq!(a.entries[&id].password.len(), 64);
        }
        #[cfg(unix)]
        {
            use std::os::unix::fs::PermissionsExt;
            let mode = |p: &Path| std::fs::metadata(p).unwrap().permissions().mode() & 0o777;
            assert_eq!(mode(a.dir()), 0o700);
            for f in ["credentials.json", "stages.users", "attach.users"] {
                assert_eq!(mode(&a.dir().join(f)), 0o600, "{f}");
            }
        }
        let stages = std::fs::read_to_string(a.stage_dictionary()).unwrap();
        assert!(!stages.contains("observer:") && !stages.contains("operator:"), "{stages}");
        assert!(stages.contains("executor:"));
        let attach = std::fs::read_to_string(a.attach_dictionary()).unwrap();
        assert!(attach.contains("observer:") && attach.contains("operator:"));
    }

    #[test]
    fn only_the_executor_and_the_human_put_robot_commands() {
        let keys = Keys::default();
        let put_command: Vec<Identity> =
            Identity::ALL.into_iter().filter(|i| rights(*i, &keys).put.contains(&keys.command())).collect();
        assert_eq!(put_command, [Identity::Human, Identity::Executor]);
        let mode: Vec<Identity> =
            Identity::ALL.into_iter().filter(|i| rights(*i, &keys).query.contains(&keys.mode())).collect();
        assert_eq!(mode, [Identity::TeachRecorder, Identity::Executor, Identity::Launcher]);
        assert!(!read_only(&keys).contains(&keys.mode()));
        for q in read_only(&keys) {
            assert!(!q.ends_with("/put") && !q.ends_with("/delete") && !q.ends_with("/add"), "{q}");
        }
    }

    #[test]
    fn where_people_attach_nobody_is_known_by_zenoh_id() {
        let data = tempfile::tempdir().unwrap();
        let c = Credentials::load_or_create(data.path()).unwrap();
        let keys = Keys::default();
        let zids = |config: &Value| -> Vec<String> {
            config["access_control"]["subjects"]
                .as_array()
                .unwrap()
                .iter()
                .filter_map(|s| s.get("zids"))
                .map(|z| z[0].as_str().unwrap().to_string())
                .collect()
        };
        assert!(zids(&c.mesh_config(&keys, Identity::Launcher)).is_empty());
        assert!(zids(&c.router_config(&keys, &["tcp/127.0.0.1:7447".into()], None)).is_empty());
        // A stage knows the stages it connects to (the launcher among them) by their ids, and nobody else.
        let plant = zids(&c.mesh_config(&keys, Identity::PlantSim));
        assert!(plant.contains(&c.zid(Identity::Launcher).to_string()));
        assert!(plant.contains(&c.zid(Identity::Executor).to_string()));
        assert!(!plant.contains(&c.zid(Identity::Observer).to_string()));
        assert!(!plant.contains(&c.zid(Identity::Operator).to_string()));
    }

    /// A mesh config with its listen endpoint and the endpoints it connects to.
    fn peer(c: &Credentials, keys: &Keys, who: Identity, listen: &str, connect: &[String]) -> zenoh::Config {
        let mut config = to_zenoh(&c.mesh_config(keys, who)).unwrap();
        config.insert_json5("listen/endpoints", &serde_json::to_string(&[listen]).unwrap()).unwrap();
        config.insert_json5("connect/endpoints", &serde_json::to_string(connect).unwrap()).unwrap();
        config
    }

    /// The policy as zenoh enforces it, on real sessions over loopback: the launcher (where people
    /// attach), the robot connected to it and the executor connected to both, as `reach up` wires them.
    /// The observer's commands and mode queries are dropped where they enter; the executor's command
    /// reaches the robot; the observer still reads the robot's state; no credentials, no session.
    #[tokio::test(flavor = "multi_thread", worker_threads = 2)]
    async fn zenoh_enforces_the_policy_between_real_sessions() {
        use crate::session::LoopbackEndpoint;
        use std::time::Duration;
        let data = tempfile::tempdir().unwrap();
        let c = Credentials::load_or_create(data.path()).unwrap();
        let keys = Keys::default();
        let (l, p) = (LoopbackEndpoint::reserve().unwrap(), LoopbackEndpoint::reserve().unwrap());
        let _launcher = zenoh::open(peer(&c, &keys, Identity::Launcher, l.as_str(), &[])).await.unwrap();
        let robot =
            zenoh::open(peer(&c, &keys, Identity::PlantSim, p.as_str(), &[l.to_string()])).await.unwrap();
        let executor = zenoh::open(peer(
            &c,
            &keys,
            Identity::Executor,
            "tcp/127.0.0.1:0",
            &[l.to_string(), p.to_string()],
        ))
        .await
        .unwrap();
        let observer =
            zenoh::open(to_zenoh(&c.client_config(Identity::Observer, &[l.to_string()], None)).unwrap())
                .await
                .unwrap();
        let commands = robot.declare_subscriber(keys.command()).await.unwrap();
        let mode = robot.declare_queryable(keys.mode()).await.unwrap();
        let state = observer.declare_subscriber(keys.state()).await.unwrap();
        tokio::time::sleep(Duration::from_millis(500)).await;

        for _ in 0..20 {
            observer.put(keys.command(), "observer").await.unwrap();
        }
        executor.put(keys.command(), "executor").await.unwrap();
        let got = tokio::time::timeout(Duration::from_secs(5), commands.recv_async()).await.unwrap().unwrap();
        assert_eq!(got.payload().to_bytes().as_ref(), b"executor");
        tokio::time::sleep(Duration::from_millis(300)).await;
        assert!(commands.try_recv().unwrap().is_none(), "an observer's command reached the robot");

        let replies = observer.get(keys.mode()).timeout(Duration::from_millis(500)).await.unwrap();
        // Dropped where it entered: the observer's own session ends it at the timeout.
        while let Ok(r) = replies.recv_async().await {
            let e = r.result().expect_err("the observer's mode query was answered");
            assert_eq!(e.payload().to_bytes().as_ref(), b"Timeout");
        }
        assert!(mode.try_recv().unwrap().is_none(), "the observer's mode query reached the robot");

        robot.put(keys.state(), "state").await.unwrap();
        let s = tokio::time::timeout(Duration::from_secs(5), state.recv_async()).await.unwrap().unwrap();
        assert_eq!(s.payload().to_bytes().as_ref(), b"state");

        let mut anonymous = zenoh::Config::default();
        anonymous.insert_json5("mode", "\"client\"").unwrap();
        anonymous.insert_json5("scouting/multicast/enabled", "false").unwrap();
        anonymous.insert_json5("connect/endpoints", &serde_json::to_string(&[l.as_str()]).unwrap()).unwrap();
        assert!(zenoh::open(anonymous).await.is_err(), "an anonymous client got a session");
    }

    #[test]
    fn the_generated_configurations_are_valid_zenoh_configurations() {
        let data = tempfile::tempdir().unwrap();
        let c = Credentials::load_or_create(data.path()).unwrap();
        let keys = Keys::default();
        for id in Identity::ALL.into_iter().filter(|i| i.is_stage()) {
            to_zenoh(&c.mesh_config(&keys, id)).unwrap();
            to_zenoh(&c.client_config(id, &["tcp/127.0.0.1:7447".into()], None)).unwrap();
        }
        to_zenoh(&c.client_config(Identity::Observer, &["tcp/127.0.0.1:7447".into()], None)).unwrap();
        to_zenoh(&c.router_config(&keys, &["tcp/127.0.0.1:7447".into()], None)).unwrap();
    }
}
