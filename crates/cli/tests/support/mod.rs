//! What the CLI's process tests share: the binary, the repository's folders, free ports.
//! (`mod support;` in a test file; each test binary uses a part of it.)
#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

/// The `dss` binary under test.
pub fn dss() -> Command {
    Command::new(env!("CARGO_BIN_EXE_dss"))
}

/// The repository's root.
pub fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// A file of `examples/`.
pub fn example(name: &str) -> PathBuf {
    root().join("examples").join(name)
}

/// A UDP port free on loopback now.
pub fn free_udp_port() -> u16 {
    std::net::UdpSocket::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port()
}

/// A TCP port free on loopback now.
pub fn free_tcp_port() -> u16 {
    std::net::TcpListener::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port()
}

/// Whether openseespy imports (`pip install openseespy`; it needs `libblas3 liblapack3`); says
/// that the test skips when not.
pub fn openseespy() -> bool {
    let ok = Command::new("python3")
        .args(["-c", "import openseespy.opensees"])
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .status()
        .is_ok_and(|s| s.success());
    if !ok {
        eprintln!("skipped: openseespy is not importable (pip install openseespy)");
    }
    ok
}
