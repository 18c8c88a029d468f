//! `vibrobot serve`: the static files of a folder over loopback HTTP, and nothing outside it.
//!
//! Each test starts its own server on a free port (`--port 0`) over a temporary folder `site`
//! whose sibling `secret.txt` must never be served, and talks to it in raw bytes.

use std::io::{BufRead, BufReader, Read, Write};
use std::net::TcpStream;
use std::path::Path;
use std::process::{Child, Command, Stdio};
use std::time::Duration;

const SECRET: &str = "TOP-SECRET-CONTENTS-5e1f";
const INDEX: &str = "<!doctype html><h1>vibrobot</h1>\n";
const WASM: &[u8] = b"\0asm\x01\0\0\0";

/// A running server, killed when dropped (a failed assertion included), and its folders.
struct Server {
    child: Child,
    port: u16,
    _dir: tempfile::TempDir,
}

impl Drop for Server {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

/// A reply: its status code, headers (names in lower case) and body.
struct Reply {
    status: u16,
    headers: Vec<(String, String)>,
    body: Vec<u8>,
}

impl Reply {
    fn header(&self, name: &str) -> Option<&str> {
        self.headers
            .iter()
            .find(|(n, _)| n == name)
            .map(|(_, v)| v.as_str())
    }

    fn body_text(&self) -> String {
        String::from_utf8_lossy(&self.body).into_owned()
    }
}

/// A temporary folder with `site/` (served) and `secret.txt` beside it.
fn site() -> tempfile::TempDir {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("secret.txt"), SECRET).unwrap();
    let site = dir.path().join("site");
    std::fs::create_dir_all(site.join("sub")).unwrap();
    std::fs::create_dir_all(site.join("docs")).unwrap();
    std::fs::create_dir_all(site.join("a")).unwrap();
    std::fs::write(site.join("index.html"), INDEX).unwrap();
    std::fs::write(site.join("app.wasm"), WASM).unwrap();
    std::fs::write(site.join("sub").join("data.csv"), "x,y\n1,2\n").unwrap();
    std::fs::write(site.join("docs").join("index.html"), "<p>docs</p>").unwrap();
    std::fs::write(site.join("with space.txt"), "spaced").unwrap();
    for name in [
        "s.css", "m.js", "m.mjs", "d.json", "i.svg", "i.png", "t.csv", "c.toml", "r.txt", "f.ico",
        "x.bin",
    ] {
        std::fs::write(site.join(name), name).unwrap();
    }
    dir
}

/// Starts `vibrobot serve --port 0 --dir SITE` over `dir` and reads the port it prints.
fn start(dir: tempfile::TempDir) -> Server {
    let site = dir.path().join("site");
    let child = Command::new(assert_cmd::cargo::cargo_bin("vibrobot"))
        .args(["serve", "--port", "0", "--dir"])
        .arg(&site)
        .stdout(Stdio::piped())
        .stderr(Stdio::inherit())
        .spawn()
        .unwrap();
    let mut server = Server {
        child,
        port: 0,
        _dir: dir,
    };
    let stdout = server.child.stdout.take().unwrap();
    let mut line = String::new();
    BufReader::new(stdout).read_line(&mut line).unwrap();
    let prefix = format!("serving {} at http://127.0.0.1:", site.display());
    let port = line
        .trim_end()
        .strip_prefix(&prefix)
        .and_then(|rest| rest.strip_suffix('/'))
        .unwrap_or_else(|| panic!("unexpected first line {line:?}"));
    server.port = port.parse().unwrap();
    server
}

fn serve_site() -> Server {
    start(site())
}

/// Sends `raw` as it is and reads the whole reply.
fn send(server: &Server, raw: &[u8]) -> Reply {
    let mut stream = TcpStream::connect(("127.0.0.1", server.port)).unwrap();
    stream
        .set_read_timeout(Some(Duration::from_secs(20)))
        .unwrap();
    stream.write_all(raw).unwrap();
    let mut bytes = Vec::new();
    stream.read_to_end(&mut bytes).unwrap();
    parse(&bytes)
}

fn get(server: &Server, target: &str) -> Reply {
    send(
        server,
        format!("GET {target} HTTP/1.1\r\nHost: localhost\r\n\r\n").as_bytes(),
    )
}

fn parse(bytes: &[u8]) -> Reply {
    let end = bytes
        .windows(4)
        .position(|w| w == b"\r\n\r\n")
        .unwrap_or_else(|| panic!("no head in {:?}", String::from_utf8_lossy(bytes)));
    let head = std::str::from_utf8(&bytes[..end]).unwrap();
    let mut lines = head.split("\r\n");
    let status_line = lines.next().unwrap();
    assert!(status_line.starts_with("HTTP/1.1 "), "{status_line}");
    let status = status_line[9..12].parse().unwrap();
    let headers = lines
        .map(|l| {
            let (name, value) = l.split_once(':').unwrap();
            (name.trim().to_ascii_lowercase(), value.trim().to_string())
        })
        .collect();
    Reply {
        status,
        headers,
        body: bytes[end + 4..].to_vec(),
    }
}

/// The reply is a refusal (4xx) and does not carry the secret.
fn assert_refused(reply: &Reply, target: &str) {
    assert!(
        (400..500).contains(&reply.status),
        "{target}: status {}",
        reply.status
    );
    assert!(
        !reply.body_text().contains(SECRET),
        "{target}: the secret was served"
    );
}

#[test]
fn index_is_served_at_root_as_html_with_the_headers() {
    let server = serve_site();
    let reply = get(&server, "/");
    assert_eq!(reply.status, 200);
    assert!(reply
        .header("content-type")
        .unwrap()
        .starts_with("text/html"));
    assert_eq!(reply.body_text(), INDEX);
    assert_eq!(
        reply.header("content-length"),
        Some(INDEX.len().to_string().as_str())
    );
    assert_eq!(reply.header("x-content-type-options"), Some("nosniff"));
    assert_eq!(reply.header("cache-control"), Some("no-cache"));
}

#[test]
fn wasm_is_served_as_application_wasm() {
    let server = serve_site();
    let reply = get(&server, "/app.wasm");
    assert_eq!(reply.status, 200);
    assert_eq!(reply.header("content-type"), Some("application/wasm"));
    assert_eq!(reply.body, WASM);
}

#[test]
fn each_extension_gets_its_content_type() {
    let server = serve_site();
    for (name, kind) in [
        ("s.css", "text/css"),
        ("m.js", "text/javascript"),
        ("m.mjs", "text/javascript"),
        ("d.json", "application/json"),
        ("i.svg", "image/svg+xml"),
        ("i.png", "image/png"),
        ("t.csv", "text/csv"),
        ("c.toml", "text/plain"),
        ("r.txt", "text/plain"),
        ("f.ico", "image/x-icon"),
        ("x.bin", "application/octet-stream"),
    ] {
        let reply = get(&server, &format!("/{name}"));
        assert_eq!(reply.status, 200, "{name}");
        let got = reply.header("content-type").unwrap();
        assert!(got.starts_with(kind), "{name}: {got}");
        assert_eq!(reply.body_text(), name);
    }
}

#[test]
fn query_fragment_and_percent_escapes_are_understood() {
    let server = serve_site();
    let reply = get(&server, "/index.html?v=3#top");
    assert_eq!(reply.status, 200);
    assert_eq!(reply.body_text(), INDEX);
    let reply = get(&server, "/with%20space.txt");
    assert_eq!(reply.status, 200);
    assert_eq!(reply.body_text(), "spaced");
}

#[test]
fn dot_dot_segments_raw_or_encoded_are_forbidden() {
    let server = serve_site();
    for target in [
        "/../secret.txt",
        "/a/../../secret.txt",
        "/%2e%2e/secret.txt",
        "/%2E%2e/secret.txt",
        "/..%2fsecret.txt",
        "/a/%2e%2e/%2e%2e/secret.txt",
        "/a/..",
    ] {
        let reply = get(&server, target);
        assert_refused(&reply, target);
        assert_eq!(reply.status, 403, "{target}");
    }
}

#[test]
fn backslashes_are_forbidden() {
    let server = serve_site();
    for target in [
        "/..\\secret.txt",
        "/..%5csecret.txt",
        "/a\\..\\..\\secret.txt",
    ] {
        let reply = get(&server, target);
        assert_refused(&reply, target);
        assert_eq!(reply.status, 403, "{target}");
    }
}

#[test]
fn targets_not_starting_with_a_slash_are_bad_requests() {
    let server = serve_site();
    for target in [
        "../secret.txt",
        "secret.txt",
        "http://localhost/../secret.txt",
        "*",
    ] {
        let reply = get(&server, target);
        assert_refused(&reply, target);
        assert_eq!(reply.status, 400, "{target}");
    }
}

#[test]
fn absolute_looking_paths_are_looked_up_inside_the_folder() {
    let server = serve_site();
    let secret = server._dir.path().join("secret.txt");
    let secret = secret.to_str().unwrap();
    for target in [
        "//etc/passwd".to_string(),
        "/etc/passwd".to_string(),
        secret.to_string(),
        format!("/{secret}"),
    ] {
        let reply = get(&server, &target);
        assert_refused(&reply, &target);
        assert_eq!(reply.status, 404, "{target}");
    }
}

#[test]
fn malformed_escapes_and_nul_bytes_are_bad_requests() {
    let server = serve_site();
    for target in ["/%zz", "/index.html%", "/%4", "/index.html%00", "/%ff%fe"] {
        let reply = get(&server, target);
        assert_eq!(reply.status, 400, "{target}");
    }
    let reply = send(&server, b"GET /index.html\0 HTTP/1.1\r\n\r\n");
    assert_eq!(reply.status, 400);
}

#[test]
fn folder_without_index_gets_404_and_no_listing() {
    let server = serve_site();
    for target in ["/sub/", "/sub", "/sub/.", "/docs"] {
        let reply = get(&server, target);
        assert_eq!(reply.status, 404, "{target}");
        assert!(!reply.body_text().contains("data.csv"), "{target} listed");
    }
    assert_eq!(get(&server, "/sub/data.csv").status, 200);
}

#[test]
fn folder_with_index_serves_its_index() {
    let server = serve_site();
    let reply = get(&server, "/docs/");
    assert_eq!(reply.status, 200);
    assert_eq!(reply.body_text(), "<p>docs</p>");
}

#[cfg(unix)]
#[test]
fn symlinks_leading_outside_the_folder_are_forbidden() {
    let dir = site();
    let site = dir.path().join("site");
    std::os::unix::fs::symlink(dir.path().join("secret.txt"), site.join("link.txt")).unwrap();
    std::os::unix::fs::symlink(dir.path(), site.join("up")).unwrap();
    std::os::unix::fs::symlink(site.join("index.html"), site.join("inside.html")).unwrap();
    let server = start(dir);
    for target in ["/link.txt", "/up/secret.txt", "/up/site/../secret.txt"] {
        let reply = get(&server, target);
        assert_refused(&reply, target);
        assert_eq!(reply.status, 403, "{target}");
    }
    // A link that stays inside is a file like any other.
    let reply = get(&server, "/inside.html");
    assert_eq!(reply.status, 200);
    assert_eq!(reply.body_text(), INDEX);
}

#[test]
fn other_methods_get_405_with_allow() {
    let server = serve_site();
    for method in ["POST", "PUT", "DELETE", "OPTIONS"] {
        let reply = send(
            &server,
            format!("{method} /index.html HTTP/1.1\r\nHost: x\r\nContent-Length: 5\r\n\r\nhello")
                .as_bytes(),
        );
        assert_eq!(reply.status, 405, "{method}");
        assert_eq!(reply.header("allow"), Some("GET, HEAD"), "{method}");
    }
}

#[test]
fn head_sends_the_headers_without_the_body() {
    let server = serve_site();
    let reply = send(&server, b"HEAD / HTTP/1.1\r\nHost: x\r\n\r\n");
    assert_eq!(reply.status, 200);
    assert!(reply
        .header("content-type")
        .unwrap()
        .starts_with("text/html"));
    assert_eq!(
        reply.header("content-length"),
        Some(INDEX.len().to_string().as_str())
    );
    assert!(reply.body.is_empty());
}

#[test]
fn oversized_request_head_gets_431() {
    let server = serve_site();
    let big = format!(
        "GET / HTTP/1.1\r\nHost: x\r\nX-Pad: {}\r\n\r\n",
        "a".repeat(32 * 1024)
    );
    let reply = send(&server, big.as_bytes());
    assert_eq!(reply.status, 431);
}

#[test]
fn client_hanging_up_mid_download_leaves_the_server_running() {
    let dir = site();
    std::fs::write(dir.path().join("site/big.bin"), vec![7u8; 32 << 20]).unwrap();
    let server = start(dir);
    for _ in 0..3 {
        let mut stream = TcpStream::connect(("127.0.0.1", server.port)).unwrap();
        stream.write_all(b"GET /big.bin HTTP/1.1\r\n\r\n").unwrap();
        // Half-closed first: the reset then finds the server's socket in CLOSE_WAIT, and its
        // next write fails with EPIPE, the error that comes with SIGPIPE.
        stream.shutdown(std::net::Shutdown::Write).unwrap();
        let mut some = [0u8; 1024];
        stream.read_exact(&mut some).unwrap();
        drop(stream);
    }
    std::thread::sleep(Duration::from_millis(200));
    let reply = get(&server, "/");
    assert_eq!(reply.status, 200);
    assert_eq!(reply.body_text(), INDEX);
}

#[test]
fn missing_folder_exits_2_naming_it_and_the_build_script() {
    let dir = tempfile::tempdir().unwrap();
    let missing = dir.path().join("dist");
    check_exit_2(&["--dir", missing.to_str().unwrap()], &missing);
}

#[test]
fn folder_without_index_html_exits_2_naming_it_and_the_build_script() {
    let dir = tempfile::tempdir().unwrap();
    check_exit_2(&["--dir", dir.path().to_str().unwrap()], dir.path());
}

#[test]
fn default_folder_is_web_dist_of_the_current_directory() {
    let dir = tempfile::tempdir().unwrap();
    let out = Command::new(assert_cmd::cargo::cargo_bin("vibrobot"))
        .args(["serve", "--port", "0"])
        .current_dir(dir.path())
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(stderr.contains("web/dist"), "{stderr}");
    assert!(stderr.contains("bash scripts/web.sh"), "{stderr}");
}

fn check_exit_2(args: &[&str], folder: &Path) {
    let out = Command::new(assert_cmd::cargo::cargo_bin("vibrobot"))
        .arg("serve")
        .args(["--port", "0"])
        .args(args)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(out.stdout.is_empty());
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(stderr.contains(folder.to_str().unwrap()), "{stderr}");
    assert!(stderr.contains("bash scripts/web.sh"), "{stderr}");
}

#[test]
fn port_in_use_exits_1_naming_the_address() {
    let dir = site();
    let taken = std::net::TcpListener::bind("127.0.0.1:0").unwrap();
    let port = taken.local_addr().unwrap().port();
    let out = Command::new(assert_cmd::cargo::cargo_bin("vibrobot"))
        .args(["serve", "--port", &port.to_string(), "--dir"])
        .arg(dir.path().join("site"))
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(stderr.contains(&format!("127.0.0.1:{port}")), "{stderr}");
    assert!(stderr.contains("in use"), "{stderr}");
}

#[test]
fn invalid_port_is_a_usage_error() {
    let out = Command::new(assert_cmd::cargo::cargo_bin("vibrobot"))
        .args(["serve", "--port", "70000"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
}
