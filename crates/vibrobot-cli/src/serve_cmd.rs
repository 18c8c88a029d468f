//! `vibrobot serve [--port N] [--bind ADDR] [--dir DIR]`: the static files of the built browser
//! app (`web/dist`, made by `bash scripts/web.sh`) over plain HTTP, so that a browser can load
//! the page and its WebAssembly module (`WebAssembly.instantiateStreaming` needs the
//! `application/wasm` type, which a `file://` page cannot get).
//!
//! The server listens on 127.0.0.1 unless `--bind` names another address: on loopback only this
//! machine can read the files; any other address shows them to the network. It prints one line,
//! `serving DIR at http://ADDR:PORT/`, once it listens (with the real port, so `--port 0` can
//! be used by scripts), and serves until it is killed.
//!
//! It is a small HTTP/1.1 server: one thread per connection (at most [`MAX_CONNECTIONS`] at a
//! time; more get 503), one request per connection (`Connection: close`), GET and HEAD only.
//! The request head is capped at [`MAX_HEAD`] bytes (431 beyond) and must arrive within
//! [`HEAD_TIMEOUT`] (408 after), so a slow client cannot hold a thread.
//!
//! What a request may read, and the status of each refusal:
//! - The target must start with `/` (`GET ../x`, `GET http://host/x` are 400); its query and
//!   fragment are dropped; it is percent-decoded, and a malformed escape, a NUL byte or a path
//!   that is not UTF-8 is 400.
//! - A `..` segment (raw or encoded: `/%2e%2e/`, `/..%2fx`) or a backslash is 403. Empty and
//!   `.` segments are skipped, so `//etc/passwd` and `/etc/passwd` are looked up inside the
//!   folder (and are 404 there).
//! - The joined path is canonicalized and must lie inside the canonical folder: a symbolic link
//!   that leads out of it is 403.
//! - Only regular files are served: a path ending in `/` serves that folder's `index.html`,
//!   and is 404 without one; a folder is never listed; anything else that is not a file is 404.
//! - Any method other than GET and HEAD is 405, with `Allow: GET, HEAD`.

use std::io::{Read, Write};
use std::net::{IpAddr, Ipv4Addr, Shutdown, SocketAddr, TcpListener, TcpStream};
use std::path::{Component, Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

use anyhow::anyhow;

use crate::failure::{input, run_err, Failure};

/// The longest request head read (request line and headers), in bytes: 431 beyond.
pub const MAX_HEAD: usize = 16 * 1024;
/// The time a client has to send its whole request head: 408 after.
pub const HEAD_TIMEOUT: Duration = Duration::from_secs(10);
/// The time a client has to take each part of a response.
const WRITE_TIMEOUT: Duration = Duration::from_secs(30);
/// The connections served at once: one more is answered 503 and closed.
pub const MAX_CONNECTIONS: usize = 64;

/// Arguments of `vibrobot serve`.
#[derive(clap::Args)]
pub struct ServeArgs {
    /// The port to listen on; 0 picks a free one (the line printed says which).
    #[arg(long, default_value_t = 8080)]
    port: u16,
    /// The address to listen on. The default, 127.0.0.1, lets only this machine in; another
    /// address (0.0.0.0, a network interface's) exposes the files to the network.
    #[arg(long, default_value_t = IpAddr::V4(Ipv4Addr::LOCALHOST))]
    bind: IpAddr,
    /// The folder of the built browser app (made by `bash scripts/web.sh`).
    #[arg(long, default_value = "web/dist")]
    dir: PathBuf,
}

/// `vibrobot serve`: listens, prints the address, and serves until killed.
pub fn serve(args: ServeArgs) -> Result<(), Failure> {
    let shown = args.dir.display();
    if !args.dir.is_dir() {
        return Err(input(anyhow!(
            "`{shown}` is not a folder: build the browser app with `bash scripts/web.sh` \
             (or name its folder with --dir)"
        )));
    }
    if !args.dir.join("index.html").is_file() {
        return Err(input(anyhow!(
            "`{shown}` has no index.html: build the browser app with `bash scripts/web.sh` \
             (or name its folder with --dir)"
        )));
    }
    let root = std::fs::canonicalize(&args.dir)
        .map_err(|e| run_err(anyhow!(e).context(format!("cannot open `{shown}`"))))?;
    let addr = SocketAddr::new(args.bind, args.port);
    let listener = TcpListener::bind(addr).map_err(|e| {
        let message = format!("cannot listen on {addr}");
        match e.kind() {
            std::io::ErrorKind::AddrInUse => {
                run_err(anyhow!(e).context(format!("{message}: the port is in use")))
            }
            // An address this machine does not have is the user's to fix.
            std::io::ErrorKind::AddrNotAvailable => input(anyhow!(e).context(message)),
            _ => run_err(anyhow!(e).context(message)),
        }
    })?;
    let local = listener.local_addr().map_err(run_err)?;
    {
        let mut out = std::io::stdout().lock();
        writeln!(out, "serving {shown} at http://{local}/")
            .and_then(|()| out.flush())
            .map_err(run_err)?;
    }
    let root = Arc::new(root);
    let active = Arc::new(AtomicUsize::new(0));
    loop {
        let stream = match listener.accept() {
            Ok((stream, _)) => stream,
            // Out of file descriptors, a connection reset before it was taken: wait, go on.
            Err(_) => {
                std::thread::sleep(Duration::from_millis(10));
                continue;
            }
        };
        if active.fetch_add(1, Ordering::SeqCst) >= MAX_CONNECTIONS {
            active.fetch_sub(1, Ordering::SeqCst);
            let mut stream = stream;
            let _ = stream.set_write_timeout(Some(Duration::from_secs(1)));
            let _ = respond_error(&mut stream, Status::Unavailable, false);
            continue;
        }
        let slot = Slot(Arc::clone(&active));
        let root = Arc::clone(&root);
        // Should no thread start, the connection closes (and the slot is given back).
        let _ = std::thread::Builder::new()
            .name("serve".into())
            .spawn(move || {
                let _slot = slot;
                handle(stream, &root);
            });
    }
}

/// One connection being served: its count is given back when the thread ends.
struct Slot(Arc<AtomicUsize>);

impl Drop for Slot {
    fn drop(&mut self) {
        self.0.fetch_sub(1, Ordering::SeqCst);
    }
}

/// The statuses the server answers.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Status {
    Ok,
    BadRequest,
    Forbidden,
    NotFound,
    MethodNotAllowed,
    Timeout,
    HeadTooLarge,
    Internal,
    Unavailable,
}

impl Status {
    fn line(self) -> &'static str {
        match self {
            Status::Ok => "200 OK",
            Status::BadRequest => "400 Bad Request",
            Status::Forbidden => "403 Forbidden",
            Status::NotFound => "404 Not Found",
            Status::MethodNotAllowed => "405 Method Not Allowed",
            Status::Timeout => "408 Request Timeout",
            Status::HeadTooLarge => "431 Request Header Fields Too Large",
            Status::Internal => "500 Internal Server Error",
            Status::Unavailable => "503 Service Unavailable",
        }
    }
}

/// Serves one request on `stream` from the folder `root` (canonical), then closes it.
fn handle(mut stream: TcpStream, root: &Path) {
    let _ = stream.set_write_timeout(Some(WRITE_TIMEOUT));
    let head = match read_head(&mut stream) {
        Ok(head) => head,
        Err(None) => return,
        Err(Some(status)) => {
            let _ = respond_error(&mut stream, status, false);
            finish(stream);
            return;
        }
    };
    let _ = answer(&mut stream, &head, root);
    finish(stream);
}

/// Reads the request head, up to and with its blank line. `Err(None)`: the client left.
fn read_head(stream: &mut TcpStream) -> Result<Vec<u8>, Option<Status>> {
    let deadline = Instant::now() + HEAD_TIMEOUT;
    let mut head = Vec::with_capacity(1024);
    let mut chunk = [0u8; 4096];
    loop {
        let left = deadline.saturating_duration_since(Instant::now());
        if left.is_zero() {
            return Err(Some(Status::Timeout));
        }
        stream.set_read_timeout(Some(left)).map_err(|_| None)?;
        let n = match stream.read(&mut chunk) {
            Ok(0) => return Err(None),
            Ok(n) => n,
            Err(e) if e.kind() == std::io::ErrorKind::Interrupted => continue,
            Err(e)
                if matches!(
                    e.kind(),
                    std::io::ErrorKind::WouldBlock | std::io::ErrorKind::TimedOut
                ) =>
            {
                return Err(Some(Status::Timeout))
            }
            Err(_) => return Err(None),
        };
        let from = head.len().saturating_sub(3);
        head.extend_from_slice(&chunk[..n]);
        if let Some(end) = head_end(&head[from..]) {
            let end = from + end;
            if end > MAX_HEAD {
                return Err(Some(Status::HeadTooLarge));
            }
            head.truncate(end);
            return Ok(head);
        }
        if head.len() > MAX_HEAD {
            return Err(Some(Status::HeadTooLarge));
        }
    }
}

/// The length of the head in `bytes` up to and with its blank line (`\r\n\r\n`, or a bare
/// `\n\n`), if it is there.
fn head_end(bytes: &[u8]) -> Option<usize> {
    (0..bytes.len()).find_map(|i| {
        let rest = &bytes[i..];
        if rest.starts_with(b"\r\n\r\n") {
            Some(i + 4)
        } else if rest.starts_with(b"\n\n") {
            Some(i + 2)
        } else {
            None
        }
    })
}

/// Answers the request of `head`.
fn answer(stream: &mut TcpStream, head: &[u8], root: &Path) -> std::io::Result<()> {
    let line_end = head.iter().position(|&b| b == b'\n').unwrap_or(head.len());
    let line = &head[..line_end];
    let line = line.strip_suffix(b"\r").unwrap_or(line);
    let Ok(line) = std::str::from_utf8(line) else {
        return respond_error(stream, Status::BadRequest, false);
    };
    let parts: Vec<&str> = line.split(' ').collect();
    let [method, target, version] = parts[..] else {
        return respond_error(stream, Status::BadRequest, false);
    };
    if !version.starts_with("HTTP/1.") {
        return respond_error(stream, Status::BadRequest, false);
    }
    let head_only = match method {
        "GET" => false,
        "HEAD" => true,
        _ => return respond_error(stream, Status::MethodNotAllowed, false),
    };
    let file = match resolve(root, target) {
        Ok(file) => file,
        Err(status) => return respond_error(stream, status, head_only),
    };
    let mut f = match std::fs::File::open(&file) {
        Ok(f) => f,
        Err(e) => {
            let status = match e.kind() {
                std::io::ErrorKind::NotFound => Status::NotFound,
                std::io::ErrorKind::PermissionDenied => Status::Forbidden,
                _ => Status::Internal,
            };
            return respond_error(stream, status, head_only);
        }
    };
    let len = match f.metadata() {
        Ok(m) if m.is_file() => m.len(),
        Ok(_) => return respond_error(stream, Status::NotFound, head_only),
        Err(_) => return respond_error(stream, Status::Internal, head_only),
    };
    write_head(stream, Status::Ok, content_type(&file), len)?;
    if head_only {
        return stream.flush();
    }
    // A plain copy through a buffer, not `std::io::copy`: on Linux that may move the bytes with
    // `sendfile(2)`, which has no MSG_NOSIGNAL, and a client that hangs up would then raise
    // SIGPIPE, which `die_on_broken_pipe` makes end the whole server. A socket write of std
    // never raises it (it sends with MSG_NOSIGNAL): the thread gets EPIPE and ends.
    let mut buf = vec![0u8; 64 * 1024];
    let mut sent = 0u64;
    while sent < len {
        let want = buf
            .len()
            .min(usize::try_from(len - sent).unwrap_or(usize::MAX));
        let n = match f.read(&mut buf[..want]) {
            Ok(0) => break, // the file shrank: the client sees a short body
            Ok(n) => n,
            Err(e) if e.kind() == std::io::ErrorKind::Interrupted => continue,
            Err(e) => return Err(e),
        };
        stream.write_all(&buf[..n])?;
        sent += n as u64;
    }
    stream.flush()
}

/// The file that `target` names inside `root` (canonical), or the status that refuses it.
fn resolve(root: &Path, target: &str) -> Result<PathBuf, Status> {
    if !target.starts_with('/') {
        return Err(Status::BadRequest);
    }
    let path = target.split(['?', '#']).next().unwrap_or_default();
    let bytes = percent_decode(path).ok_or(Status::BadRequest)?;
    if bytes.contains(&0) {
        return Err(Status::BadRequest);
    }
    let path = String::from_utf8(bytes).map_err(|_| Status::BadRequest)?;
    if path.contains('\\') {
        return Err(Status::Forbidden);
    }
    let mut rel = PathBuf::new();
    for segment in path.split('/') {
        match segment {
            "" | "." => {}
            ".." => return Err(Status::Forbidden),
            name => {
                // One plain name, nothing a platform reads as a root or a drive.
                let mut parts = Path::new(name).components();
                match (parts.next(), parts.next()) {
                    (Some(Component::Normal(_)), None) => rel.push(name),
                    _ => return Err(Status::Forbidden),
                }
            }
        }
    }
    if path.ends_with('/') {
        rel.push("index.html");
    }
    let canonical = std::fs::canonicalize(root.join(rel)).map_err(|_| Status::NotFound)?;
    if !canonical.starts_with(root) {
        return Err(Status::Forbidden);
    }
    match std::fs::metadata(&canonical) {
        Ok(m) if m.is_file() => Ok(canonical),
        _ => Err(Status::NotFound),
    }
}

/// `s` with its `%XX` escapes decoded; `None` for a malformed escape.
fn percent_decode(s: &str) -> Option<Vec<u8>> {
    let bytes = s.as_bytes();
    let mut out = Vec::with_capacity(bytes.len());
    let mut i = 0;
    while i < bytes.len() {
        if bytes[i] == b'%' {
            let hex = bytes.get(i + 1..i + 3)?;
            let hex = std::str::from_utf8(hex).ok()?;
            if !hex.bytes().all(|b| b.is_ascii_hexdigit()) {
                return None;
            }
            out.push(u8::from_str_radix(hex, 16).ok()?);
            i += 3;
        } else {
            out.push(bytes[i]);
            i += 1;
        }
    }
    Some(out)
}

/// The media type of a file, by its extension.
fn content_type(path: &Path) -> &'static str {
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .unwrap_or_default()
        .to_ascii_lowercase();
    match ext.as_str() {
        "html" | "htm" => "text/html; charset=utf-8",
        "js" | "mjs" => "text/javascript; charset=utf-8",
        "css" => "text/css; charset=utf-8",
        "wasm" => "application/wasm",
        "json" => "application/json",
        "svg" => "image/svg+xml",
        "png" => "image/png",
        "csv" => "text/csv; charset=utf-8",
        // Shown by a browser as text, where application/toml would be downloaded.
        "toml" | "txt" => "text/plain; charset=utf-8",
        "ico" => "image/x-icon",
        _ => "application/octet-stream",
    }
}

/// Writes the status line and headers of a response whose body is `len` bytes.
fn write_head(stream: &mut TcpStream, status: Status, kind: &str, len: u64) -> std::io::Result<()> {
    let mut head = format!(
        "HTTP/1.1 {}\r\nContent-Type: {kind}\r\nContent-Length: {len}\r\n\
         X-Content-Type-Options: nosniff\r\nCache-Control: no-cache\r\nConnection: close\r\n",
        status.line()
    );
    if status == Status::MethodNotAllowed {
        head.push_str("Allow: GET, HEAD\r\n");
    }
    head.push_str("\r\n");
    stream.write_all(head.as_bytes())
}

/// A refusal: its status line as a plain-text body (none for HEAD).
fn respond_error(stream: &mut TcpStream, status: Status, head_only: bool) -> std::io::Result<()> {
    let body = format!("{}\n", status.line());
    write_head(
        stream,
        status,
        "text/plain; charset=utf-8",
        body.len() as u64,
    )?;
    if !head_only {
        stream.write_all(body.as_bytes())?;
    }
    stream.flush()
}

/// Ends the response and reads what the client still sends (a body not read, say) for a
/// moment, so that closing does not reset the connection before the client has the answer.
fn finish(mut stream: TcpStream) {
    if stream.shutdown(Shutdown::Write).is_err() {
        return;
    }
    let deadline = Instant::now() + Duration::from_secs(2);
    let mut sink = [0u8; 4096];
    let mut drained = 0usize;
    while drained < 1 << 20 {
        let left = deadline.saturating_duration_since(Instant::now());
        if left.is_zero() || stream.set_read_timeout(Some(left)).is_err() {
            return;
        }
        match stream.read(&mut sink) {
            Ok(0) | Err(_) => return,
            Ok(n) => drained += n,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn percent_decode_decodes_escapes_and_refuses_malformed_ones() {
        assert_eq!(percent_decode("/a%20b").unwrap(), b"/a b");
        assert_eq!(percent_decode("/%2e%2E").unwrap(), b"/..");
        assert!(percent_decode("/%zz").is_none());
        assert!(percent_decode("/%4").is_none());
        assert!(percent_decode("/%+1").is_none());
    }

    #[test]
    fn head_end_finds_the_blank_line() {
        assert_eq!(head_end(b"GET / HTTP/1.1\r\n\r\nrest"), Some(18));
        assert_eq!(head_end(b"GET / HTTP/1.1\n\n"), Some(16));
        assert_eq!(head_end(b"GET / HTTP/1.1\r\n"), None);
    }
}
