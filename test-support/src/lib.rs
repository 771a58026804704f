//! # test-support — what reach's tests share (dev-only)
//!
//! - [`process`]: a stage binary started as a child process, killed when dropped, found next to the test
//!   binary (cargo builds every workspace binary into the same target directory);
//! - [`session`]: loopback zenoh sessions for tests (peer mode, multicast scouting off, explicit
//!   `tcp/127.0.0.1` endpoints);
//! - [`fixtures`]: the minimum-jerk reach and the robot models the tests move and check;
//! - [`fuzz`]: the replay of the fuzz targets' kept inputs (`fuzz/`);
//! - [`netns`]: network namespaces joined to the test's by veth links, with packet loss (nftables);
//! - [`delay_line`]: a TCP forwarder that delays both directions by a fixed time (netem's fixed delay,
//!   where the kernel has no netem).

pub mod delay_line;
pub mod fixtures;
pub mod fuzz;
pub mod netns;
pub mod process;
pub mod session;
