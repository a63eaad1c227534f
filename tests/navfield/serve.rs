//! `navfield serve`, through HTTP as a script or the page uses it: status codes and one-line
//! errors, the Host and Origin check, the body cap, answers equal to the command line's
//! outputs for the same inputs, and a newer request (or a client gone away) ending an older
//! one's work.

use std::io::{BufRead, BufReader, Read, Write};
use std::net::TcpStream;
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use serde_json::{Value, json};

/// A running `navfield serve`, stopped when dropped.
struct Server {
    child: Child,
    port: u16,
}

impl Server {
    fn start(args: &[&str]) -> Server {
        let mut child = Command::new(crate::common::navfield_bin())
            .arg("serve")
            .args(args)
            .args(["--port", "0", "--backend", "cpu"])
            .stdout(Stdio::piped())
            .stderr(Stdio::null())
            .spawn()
            .unwrap();
        let mut line = String::new();
        BufReader::new(child.stdout.take().unwrap()).read_line(&mut line).unwrap();
        let url =
            line.trim().strip_prefix("navfield explorer: ").unwrap_or_else(|| panic!("first line {line:?}"));
        let port = url.trim_start_matches("http://127.0.0.1:").trim_end_matches('/').parse().unwrap();
        Server { child, port }
    }

    /// Sends one request (Host naming the server unless `host` says otherwise) and reads
    /// the whole answer: status, headers (lower-case names), body.
    fn send(&self, method: &str, path: &str, body: &[u8], headers: &[(&str, &str)]) -> Answer {
        let mut s = TcpStream::connect(("127.0.0.1", self.port)).unwrap();
        let host = format!("127.0.0.1:{}", self.port);
        let mut head =
            format!("{method} {path} HTTP/1.1\r\nConnection: close\r\nContent-Length: {}\r\n", body.len());
        if !headers.iter().any(|(k, _)| k.eq_ignore_ascii_case("host")) {
            head.push_str(&format!("Host: {host}\r\n"));
        }
        for (k, v) in headers {
            head.push_str(&format!("{k}: {v}\r\n"));
        }
        head.push_str("Content-Type: application/json\r\n\r\n");
        s.write_all(head.as_bytes()).unwrap();
        // A body the server refuses early may not be read whole: the answer still comes.
        let _ = s.write_all(body);
        let mut raw = Vec::new();
        s.read_to_end(&mut raw).unwrap();
        Answer::parse(&raw)
    }

    fn post(&self, path: &str, body: &Value) -> Answer {
        self.send("POST", path, body.to_string().as_bytes(), &[])
    }

    fn progress(&self, channel: &str) -> Value {
        self.send("GET", &format!("/api/progress?channel={channel}"), b"", &[]).json()
    }
}

impl Drop for Server {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

struct Answer {
    status: u16,
    headers: Vec<(String, String)>,
    body: Vec<u8>,
}

impl Answer {
    fn parse(raw: &[u8]) -> Answer {
        let split = raw.windows(4).position(|w| w == b"\r\n\r\n").expect("a header block");
        let head = String::from_utf8_lossy(&raw[..split]).to_string();
        let mut lines = head.lines();
        let status = lines.next().unwrap().split_whitespace().nth(1).unwrap().parse().unwrap();
        let headers: Vec<(String, String)> = lines
            .filter_map(|l| l.split_once(':'))
            .map(|(k, v)| (k.trim().to_ascii_lowercase(), v.trim().to_string()))
            .collect();
        let mut body = raw[split + 4..].to_vec();
        if headers.iter().any(|(k, v)| k == "transfer-encoding" && v.contains("chunked")) {
            body = unchunk(&body);
        }
        Answer { status, headers, body }
    }

    fn header(&self, name: &str) -> Option<&str> {
        self.headers.iter().find(|(k, _)| k == name).map(|(_, v)| v.as_str())
    }

    fn json(&self) -> Value {
        serde_json::from_slice(&self.body)
            .unwrap_or_else(|e| panic!("{e}: {}", String::from_utf8_lossy(&self.body)))
    }

    fn error(&self) -> String {
        self.json()["error"].as_str().expect("an error message").to_string()
    }
}

fn unchunk(mut b: &[u8]) -> Vec<u8> {
    let mut out = Vec::new();
    loop {
        let eol = b.windows(2).position(|w| w == b"\r\n").unwrap();
        let n = usize::from_str_radix(std::str::from_utf8(&b[..eol]).unwrap().trim(), 16).unwrap();
        if n == 0 {
            return out;
        }
        out.extend_from_slice(&b[eol + 2..eol + 2 + n]);
        b = &b[eol + 4 + n..];
    }
}

fn eight() -> String {
    std::fs::read_to_string("worlds/eight.toml").unwrap()
}

/// Runs the binary, expecting success.
fn navfield(args: &[&str]) {
    let o = Command::new(crate::common::navfield_bin()).args(args).output().unwrap();
    assert!(o.status.success(), "navfield {args:?}: {}", String::from_utf8_lossy(&o.stderr));
}

#[test]
fn the_server_answers_with_status_codes_and_one_line_errors() {
    let server = Server::start(&["worlds/eight.toml"]);
    let page = server.send("GET", "/", b"", &[]);
    assert_eq!(page.status, 200);
    assert!(page.header("content-type").unwrap().starts_with("text/html"));
    let start = server.send("GET", "/api/start", b"", &[]).json();
    assert_eq!(start["toml"].as_str().unwrap(), eight());
    assert_eq!(server.send("GET", "/nowhere", b"", &[]).status, 404);
    assert_eq!(server.send("GET", "/page/nothing.js", b"", &[]).status, 404);

    // Bad JSON, a body that is no object, an unknown key, a bad value: 400, one line each.
    for (body, says) in [
        (&b"{not json"[..], "the request body is not JSON"),
        (b"[1, 2]", "must be a JSON object"),
        (br#"{"world": "x", "resolution": 5}"#, "unknown key 'resolution' for /api/basin"),
        (br#"{"res": 64}"#, "world: missing"),
    ] {
        let a = server.send("POST", "/api/basin", body, &[]);
        assert_eq!(a.status, 400, "{}", String::from_utf8_lossy(body));
        let e = a.error();
        assert!(e.contains(says) && !e.contains('\n'), "{e}");
    }
    let w = eight();
    for (extra, says) in [
        (json!({"k": 15, "res": 5000}), "res: expected a whole number from 1 to 1024"),
        (json!({"k": 2000}), "the explorer takes k up to 1000"),
        (json!({"k": -1}), "k"),
        (json!({"k": 15, "array": "everything"}), "array 'everything'"),
        (json!({"k": 15, "format": "gif"}), "format 'gif'"),
        (json!({"field": "other", "k": 15}), "the run parameters"),
    ] {
        let mut body = extra.clone();
        body["world"] = w.clone().into();
        let a = server.post("/api/basin", &body);
        assert_eq!(a.status, 400, "{extra}");
        assert!(a.error().contains(says), "{extra}: {}", a.error());
    }

    // An invalid world: the message `navfield check` gives, after the file's name.
    let dir = tempfile::tempdir().unwrap();
    let bad = w.replacen("center = [10.0, 3.0]", "center = [0.5, 10.0]", 1);
    let path = dir.path().join("bad.toml");
    std::fs::write(&path, &bad).unwrap();
    let cli = Command::new(crate::common::navfield_bin()).arg("check").arg(&path).output().unwrap();
    assert_eq!(cli.status.code(), Some(2));
    let cli_line = String::from_utf8_lossy(&cli.stderr).trim().to_string();
    let cli_message = cli_line.strip_prefix(&format!("error: {}: ", path.display())).unwrap();
    for endpoint in ["/api/check", "/api/basin", "/api/equilibria"] {
        let a = server.post(endpoint, &json!({"world": bad, "k": 15}));
        assert_eq!(a.status, 400);
        assert_eq!(a.error(), format!("world: {cli_message}"));
    }

    // The body cap, a foreign Host (DNS rebinding) and another site's page.
    let big = vec![b' '; (1 << 20) + 10];
    let a = server.send("POST", "/api/basin", &big, &[]);
    assert_eq!(a.status, 413);
    assert!(a.error().contains("larger than"));
    for host in ["evil.example:80", &format!("evil.example:{}", server.port), "127.0.0.1:1"] {
        let a = server.send("GET", "/api/start", b"", &[("Host", host)]);
        assert_eq!(a.status, 403, "{host}");
        assert!(a.error().contains("is not this server"));
    }
    assert_eq!(server.send("GET", "/", b"", &[("Host", &format!("localhost:{}", server.port))]).status, 200);
    let a = server.send("POST", "/api/check", br#"{"world": "x"}"#, &[("Origin", "http://evil.example")]);
    assert_eq!(a.status, 403);
    let own = format!("http://127.0.0.1:{}", server.port);
    let a = server.send("POST", "/api/check", w.replace('"', "\\\"").as_bytes(), &[("Origin", &own)]);
    assert_eq!(a.status, 400, "its own page passes the check and gets the body's error");

    // After all these, the server still answers.
    let ok = server.post("/api/check", &json!({"world": w}));
    assert_eq!(ok.status, 200);
    assert_eq!(ok.json()["valid"], true);
}

#[test]
fn answers_are_the_command_lines_outputs() {
    let server = Server::start(&["worlds/eight.toml"]);
    let dir = tempfile::tempdir().unwrap();
    let w = eight();
    // Basin arrays, exact and refined, byte for byte as `basin --npy` writes them.
    for (refine, flags) in [(false, vec![]), (true, vec!["--refine"])] {
        let prefix = dir.path().join(format!("m{refine}"));
        let prefix = prefix.to_str().unwrap();
        let mut args =
            vec!["basin", "worlds/eight.toml", "--k", "12", "--res", "48", "--npy", prefix, "--quiet"];
        args.extend(&flags);
        args.extend(["--backend", "cpu", "--out", "/dev/null"]);
        navfield(&args);
        for array in ["labels", "attractor", "steps", "computed"] {
            let a = server.post(
                "/api/basin",
                &json!({"world": w, "k": 12, "res": 48, "refine": refine, "array": array}),
            );
            assert_eq!(a.status, 200, "{}", String::from_utf8_lossy(&a.body));
            let file = std::fs::read(format!("{prefix}.{array}.npy")).unwrap();
            assert!(a.body == file, "{array}, refine {refine}: the API's bytes differ from basin --npy's");
        }
        let summary = server
            .post("/api/basin", &json!({"world": w, "k": 12, "res": 48, "refine": refine, "raster": true}))
            .json();
        let manifest: Value =
            serde_json::from_slice(&std::fs::read(format!("{prefix}.manifest.json")).unwrap()).unwrap();
        for key in ["fractions", "attractors", "saddles", "grid", "basin_entropy", "agent_steps"] {
            assert_eq!(summary[key], manifest[key], "{key}");
        }
        let raster = summary["raster"].as_str().unwrap();
        assert!(raster.starts_with("data:image/png;base64,"));
    }

    // Equilibria, as `equilibria --json` writes them.
    let path = dir.path().join("eq.json");
    navfield(&[
        "equilibria",
        "worlds/eight.toml",
        "--field",
        "corrected",
        "--k",
        "9",
        "--json",
        path.to_str().unwrap(),
    ]);
    let cli: Value = serde_json::from_slice(&std::fs::read(&path).unwrap()).unwrap();
    let api = server.post("/api/equilibria", &json!({"world": w, "field": "corrected", "k": 9})).json();
    for key in ["equilibria", "counts", "poincare_hopf", "basin_clusters", "field", "k", "outer_barrier"] {
        assert_eq!(api[key], cli[key], "{key}");
    }
    assert!(!api["equilibria"].as_array().unwrap().is_empty());

    // A trajectory ends where `simulate` says.
    let out = Command::new(crate::common::navfield_bin())
        .args([
            "simulate",
            "worlds/eight.toml",
            "--k",
            "15",
            "--start",
            "-15,5",
            "--start",
            "0.5,16",
            "--backend",
            "cpu",
        ])
        .output()
        .unwrap();
    let csv = String::from_utf8_lossy(&out.stdout).to_string();
    let t =
        server.post("/api/trajectory", &json!({"world": w, "k": 15, "starts": [[-15, 5], [0.5, 16]]})).json();
    for (i, row) in csv.lines().skip(1).enumerate() {
        let cols: Vec<&str> = row.split(',').collect();
        let r = &t["results"][i];
        assert_eq!(r["outcome"], cols[1], "{row}");
        assert_eq!(r["steps"].to_string(), cols[2], "{row}");
        for d in 0..2 {
            assert_eq!(r["position"][d].as_f64().unwrap(), cols[4 + d].parse::<f64>().unwrap(), "{row}");
        }
        let path = t["paths"][i].as_array().unwrap();
        assert_eq!(path.last().unwrap(), &r["position"], "a path ends at its result");
    }

    // A continuation, as `continue --json` writes it, with its plot on request.
    let table = dir.path().join("c.csv");
    let cjson = dir.path().join("c.json");
    navfield(&[
        "continue",
        "worlds/flat.toml",
        "--field",
        "navigation",
        "--k",
        "2..12:2",
        "--out",
        table.to_str().unwrap(),
        "--json",
        cjson.to_str().unwrap(),
        "--quiet",
    ]);
    let cli: Value = serde_json::from_slice(&std::fs::read(&cjson).unwrap()).unwrap();
    let flat = std::fs::read_to_string("worlds/flat.toml").unwrap();
    let api = server
        .post(
            "/api/continue",
            &json!({"world": flat, "field": "navigation", "ks": "2..12:2", "figure": "svg"}),
        )
        .json();
    for key in ["ks", "branches", "critical_k"] {
        assert_eq!(api[key], cli[key], "{key}");
    }
    assert!(api["svg"].as_str().unwrap().starts_with("<svg"));
    let pdf = server.post(
        "/api/continue",
        &json!({"world": flat, "field": "navigation", "ks": "2..12:2", "format": "pdf"}),
    );
    assert_eq!(pdf.header("content-type"), Some("application/pdf"));
    assert!(pdf.body.starts_with(b"%PDF"));

    // Figures in each format, with the command's provenance.
    for (format, magic) in [("png", &b"\x89PNG"[..]), ("svg", b"<svg"), ("pdf", b"%PDF")] {
        let a = server.post("/api/basin", &json!({"world": w, "k": 15, "res": 32, "format": format}));
        assert_eq!(a.status, 200);
        assert!(a.body.starts_with(magic), "{format}");
        assert!(a.header("content-disposition").unwrap().contains(&format!("basin.{format}")));
        let f = server.post("/api/field", &json!({"world": w, "k": 15, "res": 32, "format": format}));
        assert!(f.body.starts_with(magic), "field {format}");
    }
}

#[test]
fn the_edited_form_is_the_same_world() {
    let server = Server::start(&[]);
    // The embedded world, and a world whose obstacles are written as A and r (2-D and 3-D).
    let start = server.send("GET", "/api/start", b"", &[]).json();
    for text in [
        start["toml"].as_str().unwrap().to_string(),
        std::fs::read_to_string("worlds/ellipsoids3d.toml").unwrap(),
        "[workspace]\ncenter = [0.0, 0.0]\nradius = 10.0\n[potential]\ntarget = [0.0, 0.0]\n\
         [[obstacles]]\ncenter = [3.0, 2.0]\nA = [[2.0, 0.5], [0.5, 1.0]]\nr = 1.0\n"
            .to_string(),
    ] {
        let checked = server.post("/api/check", &json!({"world": text}));
        assert_eq!(checked.status, 200, "{}", checked.error());
        let checked = checked.json();
        let original = navfield::World::from_toml(&text).unwrap();
        let edited: navfield::WorldSpec = serde_json::from_value(checked["world"].clone()).unwrap();
        let edited = navfield::World::from_spec(edited).unwrap();
        let obstacles = checked["world"]["obstacles"].as_array().unwrap();
        assert!(
            obstacles.iter().all(|o| o.get("semi_axes").is_some() && o.get("A").is_none()),
            "by geometry"
        );
        for (a, b) in original.obstacles.iter().zip(&edited.obstacles) {
            let (sa, sb) = (&a.a / (a.r * a.r), &b.a / (b.r * b.r));
            assert!((sa - sb).amax() < 1e-9 * (1.0 + (&a.a / (a.r * a.r)).amax()), "the same ellipsoid");
        }
        let again = navfield::World::from_toml(checked["toml"].as_str().unwrap()).unwrap();
        assert_eq!(again.to_toml(), original.to_toml());
    }
}

/// Waits until `ok` holds of the channel's progress.
fn wait_for(server: &Server, channel: &str, ok: impl Fn(&Value) -> bool) -> Value {
    let until = Instant::now() + Duration::from_secs(120);
    loop {
        let p = server.progress(channel);
        if ok(&p) {
            return p;
        }
        assert!(Instant::now() < until, "waited two minutes for {channel}: {p}");
        std::thread::sleep(Duration::from_millis(20));
    }
}

#[test]
fn a_newer_request_ends_the_older_ones_work() {
    let server = std::sync::Arc::new(Server::start(&["worlds/eight.toml"]));
    // A map that would take minutes: 1024² exact, no stall detection, the largest budget.
    let long = json!({"world": eight(), "k": 15, "res": 1024, "stall": false, "max_steps": 200000, "channel": "map"});
    let s = server.clone();
    let older = std::thread::spawn(move || s.post("/api/basin", &long));
    wait_for(&server, "map", |p| p["running"] == true);
    let newer = server.post("/api/basin", &json!({"world": eight(), "k": 15, "res": 16, "channel": "map"}));
    assert_eq!(newer.status, 200);
    let older = older.join().unwrap();
    assert_eq!(older.status, 409, "{}", String::from_utf8_lossy(&older.body));
    assert!(older.error().starts_with("cancelled"));
    let p = server.progress("map");
    assert_eq!(p["what"], "basin");
    assert!(p["jobs"]["cancelled"].as_u64().unwrap() >= 1 && p["jobs"]["running"] == 0, "{p}");

    // A client that goes away ends its job too: the lane is free for the next one.
    let long = json!({"world": eight(), "k": 15, "res": 1024, "stall": false, "max_steps": 200000, "channel": "gone"});
    let mut s = TcpStream::connect(("127.0.0.1", server.port)).unwrap();
    let body = long.to_string();
    write!(
        s,
        "POST /api/basin HTTP/1.1\r\nHost: 127.0.0.1:{}\r\nContent-Length: {}\r\n\r\n{body}",
        server.port,
        body.len()
    )
    .unwrap();
    wait_for(&server, "gone", |p| p["running"] == true);
    drop(s);
    wait_for(&server, "gone", |p| p["cancelled"] == true && p["busy"] == false && p["jobs"]["running"] == 0);
    let after = server.post("/api/basin", &json!({"world": eight(), "k": 15, "res": 16}));
    assert_eq!(after.status, 200);
}

#[test]
#[cfg(unix)]
fn ctrl_c_ends_the_server_and_it_writes_nothing() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::copy("worlds/eight.toml", dir.path().join("w.toml")).unwrap();
    let mut server = Server::start(&[dir.path().join("w.toml").to_str().unwrap()]);
    // A job in flight when the signal comes.
    let body = json!({"world": eight(), "k": 15, "res": 1024, "stall": false, "channel": "c"}).to_string();
    let mut s = TcpStream::connect(("127.0.0.1", server.port)).unwrap();
    write!(
        s,
        "POST /api/basin HTTP/1.1\r\nHost: 127.0.0.1:{}\r\nContent-Length: {}\r\n\r\n{body}",
        server.port,
        body.len()
    )
    .unwrap();
    wait_for(&server, "c", |p| p["running"] == true);
    assert_eq!(unsafe { libc::kill(server.child.id() as i32, libc::SIGINT) }, 0);
    let status = server.child.wait().unwrap();
    assert_eq!(status.code(), Some(130), "{status:?}");
    let files: Vec<_> = std::fs::read_dir(dir.path()).unwrap().map(|e| e.unwrap().file_name()).collect();
    assert_eq!(files, ["w.toml"], "the server wrote no file beside its world");
}
