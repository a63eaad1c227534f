//! Batches run as a stream of tiles, two in flight. Each round submits one dispatch per
//! running tile, with the final states of the tiles that ended in the round before; while
//! the GPU works, the host converts the tiles that ended into results, hands finished
//! batches to the caller in order and prepares the next tile. A tile starts beside a running
//! one once that one's moving agents are fewer than half its agents, so that a tile's slowest
//! agents do not leave the GPU idle: at most two tiles run at once.

use std::collections::VecDeque;
use std::rc::Rc;
use std::time::{Duration, Instant};

use rayon::prelude::*;

use super::layout::{Dim2, Dim3, Records};
use super::{
    GpuBackend, MAX_STEPS_PER_DISPATCH, MIN_STEPS_PER_DISPATCH, Phases, SceneBuffers, StopBuffers, Tile,
    finals_of, initial_states, result_of,
};
use crate::Batch;
use crate::error::{Error, Result};
use crate::shaders::Precision;
use navfield_math::flow::AgentResult;

/// Steps of a stream's first dispatch; the measured dispatch times set the rest.
const FIRST_STEPS: u32 = 64;

/// A batch's buffers, which its tiles share, and the most steps one of its dispatches may
/// take.
struct Prepared {
    buffers: (SceneBuffers, StopBuffers),
    max_steps: u32,
}

/// Agents of one batch, `ids` indexing its agents, and their initial states: a tile to be.
struct Part<A> {
    batch: usize,
    ids: Vec<usize>,
    states: Vec<A>,
    prepared: Rc<Prepared>,
}

/// A tile on the GPU. Once its agents have all ended, its final states travel with the
/// next round's submission.
struct Flight {
    batch: usize,
    ids: Vec<usize>,
    tile: Tile,
    prepared: Rc<Prepared>,
}

impl Flight {
    /// No agent of the tile moves (a tile starts with at least one).
    fn ended(&self) -> bool {
        self.tile.active == 0
    }
}

/// A batch's results, filled in as its tiles end.
struct Results {
    results: Vec<Option<AgentResult>>,
    tiles_left: usize,
}

struct Stream<'a, 'm, 'd, R: Records> {
    backend: &'a GpuBackend,
    dim: usize,
    first: Option<&'a Batch>,
    more: Option<&'a mut (dyn FnMut() -> Result<Option<Batch>> + 'm)>,
    done: &'a mut (dyn FnMut(Vec<AgentResult>) -> Result<()> + 'd),
    /// Agents per tile (`GpuBackend::tile_len`).
    tile_len: usize,
    waiting: VecDeque<Part<R::Agent>>,
    flights: Vec<Flight>,
    /// Tiles whose final states came back in the last round, to convert.
    ended: Vec<(Flight, Vec<u8>)>,
    /// The results of the batches not yet handed to `done`, from batch `delivered` on.
    results: VecDeque<Results>,
    delivered: usize,
    /// Whether every batch has been taken from the source.
    exhausted: bool,
    /// The last round's steps per dispatch, and its agent-steps per second.
    steps: u32,
    rate: Option<f64>,
}

impl GpuBackend {
    /// Runs `first`, then the batches `more` gives, handing each one's results to `done` in
    /// order. Every batch must have `first`'s dimension.
    pub(super) fn stream(
        &self,
        first: &Batch,
        more: Option<&mut dyn FnMut() -> Result<Option<Batch>>>,
        done: &mut dyn FnMut(Vec<AgentResult>) -> Result<()>,
    ) -> Result<()> {
        match (first.dim(), self.precision) {
            (2, Precision::F32) => self.stream_in::<Dim2<f32>>(first, more, done),
            (2, Precision::F64) => self.stream_in::<Dim2<f64>>(first, more, done),
            (_, Precision::F32) => self.stream_in::<Dim3<f32>>(first, more, done),
            (_, Precision::F64) => self.stream_in::<Dim3<f64>>(first, more, done),
        }
    }

    fn stream_in<R: Records>(
        &self,
        first: &Batch,
        more: Option<&mut dyn FnMut() -> Result<Option<Batch>>>,
        done: &mut dyn FnMut(Vec<AgentResult>) -> Result<()>,
    ) -> Result<()> {
        let mut s = Stream::<R> {
            backend: self,
            dim: first.dim(),
            first: Some(first),
            more,
            done,
            tile_len: self.tile_len(size_of::<R::Agent>()),
            waiting: VecDeque::new(),
            flights: Vec::new(),
            ended: Vec::new(),
            results: VecDeque::new(),
            delivered: 0,
            exhausted: false,
            steps: FIRST_STEPS,
            rate: None,
        };
        s.run()
    }
}

impl<R: Records> Stream<'_, '_, '_, R> {
    fn run(&mut self) -> Result<()> {
        loop {
            let last = self.host(
                |p| &mut p.host_alone,
                |s| {
                    s.pull()?;
                    s.start()?;
                    if !s.flights.is_empty() {
                        return Ok::<_, Error>(false);
                    }
                    // Nothing left to run: the last tiles' results, then the end.
                    s.convert_ended()?;
                    s.deliver()?;
                    Ok(true)
                },
            )?;
            if last {
                return Ok(());
            }
            self.round()?;
        }
    }

    /// Runs host work `f`, adding its time less the uploads within it to the phase `pick`.
    fn host<T>(&mut self, pick: fn(&mut Phases) -> &mut Duration, f: impl FnOnce(&mut Self) -> T) -> T {
        let (started, uploaded) = (Instant::now(), self.backend.phase(|p| &mut p.upload));
        let out = f(self);
        let uploads = self.backend.phase(|p| &mut p.upload).saturating_sub(uploaded);
        self.backend.add_time(pick, started.elapsed().saturating_sub(uploads));
        out
    }

    /// One submission: a dispatch per running tile and the final states of the tiles that
    /// ended; the host's work while it runs; the wait, and what came back.
    fn round(&mut self) -> Result<()> {
        let b = self.backend;
        let mut enc = b.ctx.device.create_command_encoder(&Default::default());
        let mut reads = Vec::with_capacity(self.flights.len());
        let steps = self.steps_per_dispatch();
        let mut agent_steps = 0.0;
        for f in &self.flights {
            if f.ended() {
                reads.push((&f.tile.finals, GpuBackend::finals_size::<R::Agent>(&f.tile)));
            } else {
                let k = steps.min(f.prepared.max_steps);
                b.encode_advance(&mut enc, &f.tile, k);
                reads.push((&f.tile.live, GpuBackend::live_size(&f.tile)));
                agent_steps += f.tile.active as f64 * f64::from(k);
            }
        }
        self.steps = steps;
        let submitted = Instant::now();
        let reading = b.timed(|p| &mut p.dispatch, || b.ctx.submit_reading(enc, &reads));
        self.host(
            |p| &mut p.host_beside,
            |s| {
                s.convert_ended()?;
                s.deliver()?;
                s.pull()
            },
        )?;
        let bytes = b.timed(|p| &mut p.dispatch, || b.ctx.collect(reading))?;
        let wall = submitted.elapsed();
        let mut stamps = Vec::new();
        let mut running = Vec::with_capacity(self.flights.len());
        for (mut f, bytes) in std::mem::take(&mut self.flights).into_iter().zip(bytes) {
            if f.ended() {
                self.ended.push((f, bytes));
                continue;
            }
            stamps.extend(b.take_live(&mut f.tile, &bytes)?);
            running.push(f);
        }
        self.flights = running;
        // The GPU's own time where it has timestamps (the host's work beside it does not
        // count), else the round's.
        let took = b.kernel_span(stamps.into_iter()).unwrap_or(wall).max(Duration::from_micros(50));
        // A round of copies alone says nothing of the rate.
        if agent_steps > 0.0 {
            self.rate = Some(agent_steps / took.as_secs_f64());
        }
        Ok(())
    }

    /// Steps for the next round's dispatches, so that it takes about the dispatch target:
    /// from the last round's agent-steps per second (counted as if no agent ended within a
    /// dispatch, so an overestimate) and the agents moving now, which change as tiles start
    /// and agents end; at most twice the last round's steps.
    fn steps_per_dispatch(&self) -> u32 {
        let Some(rate) = self.rate else { return FIRST_STEPS };
        let moving: usize = self.flights.iter().map(|f| f.tile.active).sum();
        let want = self.backend.ctx.dispatch_target.as_secs_f64() * rate / moving.max(1) as f64;
        (want.min(2.0 * f64::from(self.steps)) as u32).clamp(MIN_STEPS_PER_DISPATCH, MAX_STEPS_PER_DISPATCH)
    }

    /// Starts waiting parts while there is room: when no tile runs, or the one running has
    /// fewer than half its agents still moving.
    fn start(&mut self) -> Result<()> {
        loop {
            let mut running = self.flights.iter().filter(|f| !f.ended());
            let room = match (running.next(), running.next()) {
                (None, _) => true,
                (Some(f), None) => f.tile.active < f.tile.len.div_ceil(2),
                _ => false,
            };
            if !room {
                return Ok(());
            }
            let Some(part) = self.waiting.pop_front() else { return Ok(()) };
            let b = self.backend;
            let tile = b.timed(|p| &mut p.upload, || b.tile::<R>(&part.prepared.buffers, &part.states))?;
            self.flights.push(Flight { batch: part.batch, ids: part.ids, tile, prepared: part.prepared });
            // The next part, ready for when room opens.
            self.pull()?;
        }
    }

    /// Takes batches from the source until a part waits or none are left: uploads each one's
    /// worlds and jobs and builds its tiles' initial states, its agents grouped by job so
    /// that a subgroup runs one field.
    fn pull(&mut self) -> Result<()> {
        while self.waiting.is_empty() && !self.exhausted {
            let owned;
            let batch = match self.first.take() {
                Some(b) => b,
                None => match self.more.as_mut().map(|next| next()).transpose()?.flatten() {
                    Some(b) => {
                        owned = b;
                        &owned
                    }
                    None => {
                        self.exhausted = true;
                        return Ok(());
                    }
                },
            };
            if batch.dim() != self.dim {
                return Err(Error::Input(format!(
                    "a stream's batches have one dimension: a {}-D batch after {}-D ones",
                    batch.dim(),
                    self.dim
                )));
            }
            let b = self.backend;
            let max_steps = b.max_steps_per_dispatch(batch)?;
            let buffers = b.timed(|p| &mut p.upload, || b.batch_buffers::<R>(batch))?;
            let prepared = Rc::new(Prepared { buffers, max_steps });
            let agents = batch.agents();
            let mut order: Vec<usize> = (0..agents.len()).collect();
            order.sort_by_key(|&i| agents[i].job);
            let index = self.delivered + self.results.len();
            let mut tiles = 0;
            for ids in order.chunks(self.tile_len) {
                self.waiting.push_back(Part {
                    batch: index,
                    ids: ids.to_vec(),
                    states: initial_states(batch, ids),
                    prepared: prepared.clone(),
                });
                tiles += 1;
            }
            self.results.push_back(Results { results: vec![None; agents.len()], tiles_left: tiles });
        }
        Ok(())
    }

    /// The results of the tiles whose final states came back, into their batches' places.
    fn convert_ended(&mut self) -> Result<()> {
        for (f, bytes) in std::mem::take(&mut self.ended) {
            let finals = finals_of::<R::Agent>(&bytes)?;
            let r = self
                .results
                .get_mut(f.batch - self.delivered)
                .ok_or_else(|| Error::Gpu("a tile of a batch already handed back".into()))?;
            let targets = &f.prepared.buffers.0.targets;
            let converted: Result<Vec<AgentResult>> =
                finals.par_iter().map(|s| result_of(s, targets)).collect();
            for (&i, result) in f.ids.iter().zip(converted?) {
                r.results[i] = Some(result);
            }
            r.tiles_left -= 1;
        }
        Ok(())
    }

    /// Hands every finished batch at the front to `done`.
    fn deliver(&mut self) -> Result<()> {
        while self.results.front().is_some_and(|r| r.tiles_left == 0) {
            let Some(r) = self.results.pop_front() else { break };
            let results: Result<Vec<AgentResult>> = r
                .results
                .into_iter()
                .map(|r| r.ok_or_else(|| Error::Gpu("an agent was lost".into())))
                .collect();
            self.delivered += 1;
            (self.done)(results?)?;
        }
        Ok(())
    }
}
