//! Where the work runs: two lanes, each a thread that owns a backend and runs one job at a
//! time (the view's maps and pictures in one, the k scans in the other, so that a scan of
//! many k never holds up the map). A job on a channel ends the one before it on the same
//! endpoint and channel, and a job whose client has gone away ends too: the backend asks
//! between chunks of agents (`Interruptible`, in chunks of about `CHUNK_TIME`), analyses that
//! use none ask between their steps, and a job that was ended before it started never runs.

use std::collections::HashMap;
use std::panic::{AssertUnwindSafe, catch_unwind};
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::{Arc, Mutex, mpsc};
use std::time::{Duration, Instant};

use navfield_engine::interrupt::Interruptible;
use navfield_engine::{Backend, BackendChoice, select_backend};
use navfield_files::{Error, Result};

/// What a chunk of agents takes at most before a stop is seen: a newer request waits for
/// no more than this.
const CHUNK_TIME: Duration = Duration::from_millis(25);
/// The most agents of one chunk on the CPU; a GPU takes a sixteenth of its batch, enough to
/// fill it (as the Python package's long calls do).
const CHUNK: usize = 1 << 15;

/// What a job answers.
pub enum Answer {
    /// A JSON document.
    Json(serde_json::Value),
    /// Bytes of a media type, with the file name a download takes.
    Bytes { media: &'static str, bytes: Vec<u8>, file: String },
}

/// A job's work: run on its lane's backend, reporting progress through the job.
pub type Work = Box<dyn FnOnce(&dyn Backend, &Job) -> Result<Answer> + Send>;

/// One request's work, as the progress endpoint and the lanes see it.
pub struct Job {
    /// The endpoint, e.g. `basin`.
    pub what: &'static str,
    cancelled: AtomicBool,
    running: AtomicBool,
    finished: AtomicBool,
    done: AtomicUsize,
    total: AtomicUsize,
    started: Instant,
}

impl Job {
    fn new(what: &'static str) -> Job {
        Job {
            what,
            cancelled: AtomicBool::new(false),
            running: AtomicBool::new(false),
            finished: AtomicBool::new(false),
            done: AtomicUsize::new(0),
            total: AtomicUsize::new(0),
            started: Instant::now(),
        }
    }

    /// Says how much of the work there is (pixels, values of k).
    pub fn total(&self, n: usize) {
        self.total.store(n, Ordering::Relaxed);
        self.done.store(0, Ordering::Relaxed);
    }

    /// Says how much of it is done.
    pub fn done(&self, n: usize) {
        self.done.store(n, Ordering::Relaxed);
    }

    /// Ends the job: it stops at its next check, or never starts.
    pub fn cancel(&self) {
        self.cancelled.store(true, Ordering::Relaxed);
    }

    fn is_cancelled(&self) -> bool {
        self.cancelled.load(Ordering::Relaxed)
    }

    /// The job as the progress endpoint reports it.
    fn record(&self) -> serde_json::Value {
        serde_json::json!({
            "what": self.what,
            "busy": !self.finished.load(Ordering::Relaxed),
            "running": self.running.load(Ordering::Relaxed),
            "cancelled": self.is_cancelled(),
            "done": self.done.load(Ordering::Relaxed),
            "total": self.total.load(Ordering::Relaxed),
            "seconds": self.started.elapsed().as_secs_f64(),
        })
    }

    /// Marks the job over: progress no longer says busy.
    fn finish(&self) {
        self.running.store(false, Ordering::Relaxed);
        self.finished.store(true, Ordering::Relaxed);
    }
}

/// Which lane a job runs in.
#[derive(Clone, Copy)]
pub enum Lane {
    /// Maps, pictures, equilibria, trajectories, checks.
    View,
    /// Continuations in k.
    Scan,
}

struct Task {
    job: Arc<Job>,
    work: Work,
    answer: tokio::sync::oneshot::Sender<Result<Answer>>,
}

/// Counts of jobs since the server started.
#[derive(Default)]
struct Counts {
    started: AtomicUsize,
    cancelled: AtomicUsize,
    finished: AtomicUsize,
    running: AtomicUsize,
}

/// The lanes, the latest job of each endpoint and channel, and the counts.
pub struct Jobs {
    view: Mutex<mpsc::Sender<Task>>,
    scan: Mutex<mpsc::Sender<Task>>,
    latest: Mutex<HashMap<(&'static str, String), Arc<Job>>>,
    /// The latest job of each channel, whatever its endpoint, for the progress endpoint.
    by_channel: Mutex<HashMap<String, Arc<Job>>>,
    counts: Arc<Counts>,
    /// The backend's name, as reports give it.
    pub backend: String,
}

impl Jobs {
    /// Starts the lanes, each with a backend of `choice`; fails as the command line's
    /// `--backend` does where none can be had.
    pub fn start(choice: BackendChoice) -> Result<Jobs> {
        let counts = Arc::new(Counts::default());
        let (view, backend, note) = lane(choice, &counts)?;
        if let Some(note) = note {
            eprintln!("note: {note}");
        }
        let (scan, ..) = lane(choice, &counts)?;
        Ok(Jobs {
            view: Mutex::new(view),
            scan: Mutex::new(scan),
            latest: Mutex::new(HashMap::new()),
            by_channel: Mutex::new(HashMap::new()),
            counts,
            backend,
        })
    }

    /// Runs `work` in `lane` as endpoint `what`'s job on `channel`, ending the job before it
    /// there; the job ends too when the returned future is dropped (the client went away).
    pub async fn run(
        &self,
        what: &'static str,
        channel: Option<String>,
        lane: Lane,
        work: Work,
    ) -> Result<Answer> {
        let job = Arc::new(Job::new(what));
        if let Some(c) = channel {
            let old = lock(&self.latest).insert((what, c.clone()), job.clone());
            if let Some(old) = old {
                old.cancel();
            }
            lock(&self.by_channel).insert(c, job.clone());
        }
        let _end = EndOnDrop(job.clone());
        let (answer, wait) = tokio::sync::oneshot::channel();
        let sender = match lane {
            Lane::View => &self.view,
            Lane::Scan => &self.scan,
        };
        self.counts.started.fetch_add(1, Ordering::Relaxed);
        lock(sender)
            .send(Task { job, work, answer })
            .map_err(|_| Error::internal("the explorer's worker has stopped"))?;
        wait.await.map_err(|_| Error::internal("the explorer's worker dropped a job"))?
    }

    /// What the latest job on `channel` is doing, with the server's counts.
    pub fn progress(&self, channel: Option<&str>) -> serde_json::Value {
        let job = channel.and_then(|c| lock(&self.by_channel).get(c).cloned());
        let mut v = match job {
            Some(j) => j.record(),
            None => serde_json::json!({ "what": null, "busy": false, "running": false }),
        };
        let c = &self.counts;
        v["jobs"] = serde_json::json!({
            "started": c.started.load(Ordering::Relaxed),
            "cancelled": c.cancelled.load(Ordering::Relaxed),
            "finished": c.finished.load(Ordering::Relaxed),
            "running": c.running.load(Ordering::Relaxed),
        });
        v
    }
}

/// Ends a job when the request that waits for it is dropped before its answer.
struct EndOnDrop(Arc<Job>);

impl Drop for EndOnDrop {
    fn drop(&mut self) {
        self.0.cancel();
    }
}

fn lock<T>(m: &Mutex<T>) -> std::sync::MutexGuard<'_, T> {
    // A job that panicked never holds these locks; a poisoned one still holds good data.
    m.lock().unwrap_or_else(|p| p.into_inner())
}

/// A lane's thread, its backend made there (a backend need not move between threads).
/// Returns its queue, the backend's name and `auto`'s note.
fn lane(choice: BackendChoice, counts: &Arc<Counts>) -> Result<(mpsc::Sender<Task>, String, Option<String>)> {
    let (tx, rx) = mpsc::channel::<Task>();
    let (ready_tx, ready_rx) = mpsc::channel::<Result<(String, Option<String>)>>();
    let counts = counts.clone();
    std::thread::Builder::new()
        .name("navfield-lane".into())
        .spawn(move || {
            let backend = match select_backend(choice, None) {
                Ok((b, note)) => {
                    let _ = ready_tx.send(Ok((b.name(), note)));
                    b
                }
                Err(e) => {
                    let _ = ready_tx.send(Err(e.into()));
                    return;
                }
            };
            for task in rx {
                serve_task(task, backend.as_ref(), &counts);
            }
        })
        .map_err(|e| Error::internal(format!("starting a worker thread: {e}")))?;
    let (name, note) =
        ready_rx.recv().map_err(|_| Error::internal("the explorer's worker stopped before it started"))??;
    Ok((tx, name, note))
}

/// Runs one task, unless it was ended before it started; a panic is the request's error,
/// never the server's end.
fn serve_task(task: Task, backend: &dyn Backend, counts: &Counts) {
    let Task { job, work, answer } = task;
    let result = if job.is_cancelled() {
        Err(navfield_engine::Error::Interrupted.into())
    } else {
        job.running.store(true, Ordering::Relaxed);
        counts.running.fetch_add(1, Ordering::Relaxed);
        let stop = || job.is_cancelled();
        let chunk = CHUNK.max(backend.batch_len() / 16);
        let interruptible = Interruptible::new(backend, chunk, &stop).with_chunk_time(CHUNK_TIME);
        let result = catch_unwind(AssertUnwindSafe(|| interruptible.scoped(|| work(&interruptible, &job))))
            .unwrap_or_else(|panic| Err(navfield_engine::Error::from_panic(&*panic).into()));
        counts.running.fetch_sub(1, Ordering::Relaxed);
        result
    };
    match &result {
        Err(navfield_files::Error::Run(navfield_engine::Error::Interrupted)) => {
            counts.cancelled.fetch_add(1, Ordering::Relaxed)
        }
        _ => counts.finished.fetch_add(1, Ordering::Relaxed),
    };
    job.finish();
    let _ = answer.send(result);
}
