//! What the Python package relies on from the library, checked here where the command line
//! shares it (issue 25): a merge checks every part's stated row count against its rows, and
//! a stop asked for reaches a backend within one chunk.

use std::cell::Cell;
use std::path::Path;
use std::process::Command;

use navfield::engine::interrupt::{Interruptible, check};
use navfield::{Agent, Backend, Batch, CpuBackend, Field, FieldKind, FlowParams, Job, Scene};

fn navfield(args: &[&str]) -> std::process::Output {
    Command::new(crate::common::navfield_bin())
        .args(args)
        .env_remove("NAVFIELD_BACKEND")
        .output()
        .expect("run navfield")
}

/// `navfield merge` with a shard whose manifest's `rows` was edited (the file's bytes, and so
/// its SHA-256, unchanged) refuses it by name, with one `error:` line and status 2; the true
/// count merges.
#[test]
fn merge_checks_the_stated_row_count_against_the_rows() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let path = |name: &str| d.join(name).to_str().unwrap().to_string();
    for i in 0..2 {
        let shard = format!("{i}/2");
        let out = path(&format!("p{i}.csv"));
        let args = [
            "sweep",
            "--m",
            "2",
            "--trials",
            "4",
            "--k",
            "20",
            "--fields",
            "navigation",
            "--max-steps",
            "500",
            "--backend",
            "cpu",
            "--shard",
            &shard,
            "--out",
            &out,
            "--quiet",
        ];
        let o = navfield(&args);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    }
    let manifest = path("p1.csv.json");
    let text = std::fs::read_to_string(&manifest).unwrap();
    let mut m: serde_json::Value = serde_json::from_str(&text).unwrap();
    let rows = m["rows"].as_u64().unwrap();
    let merged = path("m.csv");
    for wrong in [rows - 1, rows + 1, 0] {
        m["rows"] = wrong.into();
        std::fs::write(&manifest, m.to_string()).unwrap();
        let o = navfield(&["merge", &path("p0.csv"), &path("p1.csv"), "--out", &merged]);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{err}");
        assert_eq!(err.lines().count(), 1, "{err}");
        assert!(err.contains("p1.csv") && err.contains(&format!("says {wrong} rows")), "{err}");
        assert!(!Path::new(&merged).exists());
    }
    std::fs::write(&manifest, text).unwrap();
    let o = navfield(&["merge", &path("p0.csv"), &path("p1.csv"), "--out", &merged]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
}

/// A backend that asks `interrupt::check` within its one call, as the GPU's stream does
/// between dispatches: it sees the stop of the `Interruptible` around it, and nothing
/// outside one.
struct Asking(CpuBackend);

impl Backend for Asking {
    fn name(&self) -> String {
        self.0.name()
    }
    fn identity(&self) -> String {
        self.0.identity()
    }
    fn run(&self, batch: &Batch) -> navfield::engine::Result<Vec<navfield::AgentResult>> {
        check()?;
        self.0.run(batch)
    }
    fn trace(
        &self,
        batch: &Batch,
        every: u32,
    ) -> navfield::engine::Result<Vec<(navfield::flow::TracedPath, navfield::AgentResult)>> {
        self.0.trace(batch, every)
    }
    fn sample(
        &self,
        scene: &Scene,
        field: &Field,
        points: &[[f64; 3]],
    ) -> navfield::engine::Result<Vec<navfield::field::FieldSample>> {
        self.0.sample(scene, field, points)
    }
    fn raster(
        &self,
        scene: &Scene,
        field: &Field,
        grid: &navfield::Grid,
    ) -> navfield::engine::Result<Vec<navfield::field::FieldSample>> {
        self.0.raster(scene, field, grid)
    }
}

fn batch(n: usize) -> Batch {
    let flat = navfield::input::load_world(Path::new("worlds/flat.toml")).unwrap();
    let job = Job { field: Field::new(FieldKind::Navigation, None, 10.0), flow: FlowParams::default() };
    let agents =
        (0..n).map(|i| Agent { scene: 0, job: 0, start: [-5.0 + i as f64 * 0.1, 10.0, 0.0] }).collect();
    Batch::new(vec![Scene::from_world(&flat)], vec![job], agents).unwrap()
}

#[test]
fn a_stop_reaches_the_backend_within_a_chunk() {
    let inner = Asking(CpuBackend::reference());
    // Outside any Interruptible call there is nothing to ask.
    assert!(check().is_ok());
    let batch = batch(8);
    // One chunk of all 8 agents: the wrapper asks once before it; the backend's own
    // `check` asks again inside it, and that stop (the second ask) ends the call.
    let asked = Cell::new(0);
    let stop = || {
        asked.set(asked.get() + 1);
        asked.get() >= 2
    };
    let got = Interruptible::new(&inner, 8, &stop).run(&batch);
    assert!(matches!(got, Err(navfield::engine::Error::Interrupted)), "{:?}", got.map(|r| r.len()));
    assert_eq!(asked.get(), 2);
    // The slot is cleared once the call is over, also after an interruption.
    assert!(check().is_ok());
    let never = || false;
    assert_eq!(
        Interruptible::new(&inner, 8, &never).run(&batch).unwrap(),
        CpuBackend::reference().run(&batch).unwrap()
    );
}

/// A backend whose agents each take `per_agent` of wall time, recording the chunks it is
/// handed: the CPU's way, one chunk at a time.
struct Slow {
    per_agent: std::time::Duration,
    sizes: std::cell::RefCell<Vec<usize>>,
}

impl Backend for Slow {
    fn name(&self) -> String {
        "slow".into()
    }
    fn identity(&self) -> String {
        "slow".into()
    }
    fn run(&self, batch: &Batch) -> navfield::engine::Result<Vec<navfield::AgentResult>> {
        let n = batch.agents().len();
        self.sizes.borrow_mut().push(n);
        std::thread::sleep(self.per_agent * n as u32);
        let none = navfield::AgentResult {
            outcome: navfield::Outcome::InvalidStart,
            steps: 0,
            obstacle: None,
            position: [0.0; 3],
        };
        Ok(vec![none; n])
    }
    fn trace(
        &self,
        _: &Batch,
        _: u32,
    ) -> navfield::engine::Result<Vec<(navfield::flow::TracedPath, navfield::AgentResult)>> {
        unreachable!("not traced here")
    }
    fn sample(
        &self,
        _: &Scene,
        _: &Field,
        _: &[[f64; 3]],
    ) -> navfield::engine::Result<Vec<navfield::field::FieldSample>> {
        unreachable!("not sampled here")
    }
    fn raster(
        &self,
        _: &Scene,
        _: &Field,
        _: &navfield::Grid,
    ) -> navfield::engine::Result<Vec<navfield::field::FieldSample>> {
        unreachable!("not rastered here")
    }
}

/// Where agents are slow, chunks shrink to about a fifth of a second each, so that a stop
/// waits no longer than that however large the chunk allowed; where they are fast, chunks
/// grow back to the allowed size. Every result comes back, in order, either way.
#[test]
fn chunks_are_timed_to_a_fraction_of_a_second() {
    let never = || false;
    let slow = Slow { per_agent: std::time::Duration::from_micros(500), sizes: Default::default() };
    let batch = self::batch(2000);
    let got = Interruptible::new(&slow, 1 << 20, &never).run(&batch).unwrap();
    assert_eq!(got.len(), 2000);
    let sizes = slow.sizes.borrow().clone();
    assert_eq!(sizes.iter().sum::<usize>(), 2000);
    // The first chunk (1024 agents, half a second) is timed; the next ones take about 0.2 s.
    assert_eq!(sizes[0], 1024, "{sizes:?}");
    let (last, middle) = sizes[1..].split_last().unwrap();
    assert!(middle.iter().all(|&n| (256..=600).contains(&n)) && *last <= 600, "{sizes:?}");

    let fast = Slow { per_agent: std::time::Duration::ZERO, sizes: Default::default() };
    let batch = self::batch(100_000);
    Interruptible::new(&fast, 40_000, &never).run(&batch).unwrap();
    let sizes = fast.sizes.borrow().clone();
    // Four times larger per chunk at most, up to the allowed 40 000.
    assert_eq!(&sizes[..3], &[1024, 4096, 16384], "{sizes:?}");
    assert!(sizes[3..].iter().all(|&n| n <= 40_000) && sizes.contains(&40_000), "{sizes:?}");
}
