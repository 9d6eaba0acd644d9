//! A deformer as bytes: [`Deformer::to_bytes`] and [`Deformer::from_bytes`],
//! so that one built on another thread (a Web Worker, which shares no
//! memory with the page) can be handed over without factoring again.
//!
//! The snapshot holds what the deformer was given (mesh, options,
//! stiffness, pins) and what is expensive to compute from it: the two base
//! factors, as their orderings and the values of `L`. Everything else (edge
//! fits, anchors, the symbolic analyses, the pin set's low-rank system) is
//! made again on reading, by the same code from the same inputs, so the
//! read deformer solves bit for bit as the saved one; the format stays small
//! and does not change with the deformer's internals. The layout is in
//! `docs/formats.md` ("Deformer snapshot").
//!
//! Reading never trusts a count: every vector's length is checked against
//! the bytes left before it is allocated, and a checksum over the payload
//! turns a flipped byte into an error rather than a wrong deformation.

use glam::DVec2;
use nalgebra::Complex;

use super::factor::{FactorParts, SavedFactor};
use super::{DeformMode, DeformOptions, Deformer, DeformerBuild, FactorOrdering, Threads};
use crate::{Error, Handle, Mesh, Pin, PinKind};
use arap_sparse::FactorKind;

/// The version [`Deformer::to_bytes`] writes and the only one
/// [`Deformer::from_bytes`] reads (a snapshot is for handing a deformer
/// between threads of one build, not for archiving: scenes are the files).
pub const SNAPSHOT_VERSION: u32 = 1;

/// The first 8 bytes of a snapshot.
const MAGIC: &[u8; 8] = b"ARAPDEF\0";

/// Magic, version, payload length, checksum.
const HEADER_LEN: usize = 8 + 4 + 8 + 8;

/// The base factors of a snapshot, for the staged build (`staged.rs`).
#[derive(Debug)]
pub(super) struct SavedBases {
    pub(super) step1: SavedFactor<Complex<f64>>,
    pub(super) step2: SavedFactor<f64>,
}

impl Deformer {
    /// The deformer as bytes (a versioned little-endian snapshot, see
    /// `docs/formats.md`): the mesh, options, stiffness and pins, and the
    /// factorisations, so that [`Deformer::from_bytes`] gives it back
    /// without factoring. About the size of the two base factors (at 100k
    /// vertices, `docs/performance.md`).
    #[must_use]
    pub fn to_bytes(&self) -> Vec<u8> {
        let (step1, step2) = (self.base1.save(), self.base2.save());
        // One allocation of the final size (the factors are nearly all of
        // it), the header filled in last: the values are written once.
        let mut w = Writer { bytes: Vec::with_capacity(self.snapshot_size()) };
        w.bytes.resize(HEADER_LEN, 0);
        write_options(&mut w, &self.options);
        w.u64(self.mesh.vertex_count() as u64);
        w.f64_run(self.mesh.positions().iter().flat_map(|p| [p.x, p.y]), 2 * self.mesh.vertex_count());
        w.u64(self.mesh.triangle_count() as u64);
        for t in self.mesh.triangles() {
            t.iter().for_each(|&v| w.u32(v));
        }
        w.f64s(&self.stiffness);
        w.u64(self.pins.len() as u64);
        for pin in &self.pins {
            write_pin(&mut w, pin);
        }
        write_factor(&mut w, step1);
        w.f64_run(step1.values.iter().flat_map(|v| [v.re, v.im]), 2 * step1.values.len());
        write_factor(&mut w, step2);
        w.f64_run(step2.values.iter().copied(), step2.values.len());

        let mut out = w.bytes;
        let payload_len = (out.len() - HEADER_LEN) as u64;
        let sum = checksum(&out[HEADER_LEN..]);
        out[..8].copy_from_slice(MAGIC);
        out[8..12].copy_from_slice(&SNAPSHOT_VERSION.to_le_bytes());
        out[12..20].copy_from_slice(&payload_len.to_le_bytes());
        out[20..28].copy_from_slice(&sum.to_le_bytes());
        out
    }

    /// The length of [`Deformer::to_bytes`], rounded up (by at most 256
    /// bytes and 40 a pin), without writing it: how much memory a copy of the solver takes, for a caller
    /// that must know whether one fits (a browser tab has 4 GB in all).
    #[must_use]
    pub fn snapshot_size(&self) -> usize {
        let (step1, step2) = (self.base1.save(), self.base2.save());
        HEADER_LEN
            + 256
            + 16 * self.mesh.vertex_count()
            + 12 * self.mesh.triangle_count()
            + 8 * self.stiffness.len()
            + 40 * self.pins.len()
            + 4 * (step1.permutation.len() + step2.permutation.len())
            + 16 * step1.values.len()
            + 8 * step2.values.len()
    }

    /// A deformer from the bytes of [`Deformer::to_bytes`] (of this
    /// version): it solves bit for bit as the one saved. The factorisations
    /// are read, not computed; the pins are prepared again (cheap up to
    /// [`DeformOptions::max_low_rank_handles`] terms, above which the pin
    /// set's own matrices are factored, as [`Deformer::set_pins`] does).
    /// The thread count is resolved again on this machine.
    ///
    /// # Errors
    /// [`Error::BadSnapshot`] naming the part that is wrong for bytes that
    /// are not a snapshot, of another version, truncated, damaged (the
    /// checksum) or inconsistent; [`Error::OutOfMemory`] when its factors do
    /// not fit (or exceed its options' memory limit). Never panics, and
    /// allocates no more than the bytes given can fill.
    pub fn from_bytes(bytes: &[u8]) -> Result<Self, Error> {
        DeformerSnapshot::read(bytes)?.into_deformer()
    }
}

/// [`DeformerSnapshot::read`] in three stages, one per
/// [`SnapshotRead::step`] call, for a caller that spreads the work over
/// frames: the checksum, mesh and pins; the step-1 factor's values (most
/// of the bytes); the step-2 factor's. At 100k vertices in wasm the whole
/// read is about 0.25 s, more than a frame should take.
#[derive(Debug)]
pub struct SnapshotRead {
    bytes: Vec<u8>,
    /// Where the next stage reads, in the payload.
    at: usize,
    stage: ReadStage,
}

#[derive(Debug)]
enum ReadStage {
    Head,
    Step1(Box<Head>),
    Step2(Box<Head>, SavedFactor<Complex<f64>>),
    /// Finished or failed: nothing more to read.
    Over,
}

impl SnapshotRead {
    /// A read of `bytes` (a [`Deformer::to_bytes`]), nothing read yet.
    #[must_use]
    pub fn new(bytes: Vec<u8>) -> Self {
        Self { bytes, at: 0, stage: ReadStage::Head }
    }

    /// Reads the next stage; the snapshot once the last is read.
    ///
    /// # Errors
    /// As [`DeformerSnapshot::read`]; a call after the snapshot was given,
    /// or after an error, is an [`Error::BadSnapshot`] too.
    pub fn step(&mut self) -> Result<Option<DeformerSnapshot>, Error> {
        let stage = std::mem::replace(&mut self.stage, ReadStage::Over);
        let payload = match stage {
            ReadStage::Head => check_header(&self.bytes)?,
            _ => self.bytes.get(HEADER_LEN..).unwrap_or_default(),
        };
        let mut r = Reader { bytes: payload, at: self.at };
        let next = match stage {
            ReadStage::Head => ReadStage::Step1(Box::new(read_head(&mut r)?)),
            ReadStage::Step1(head) => ReadStage::Step2(head, read_step1(&mut r)?),
            ReadStage::Step2(head, step1) => {
                let step2 = read_step2(&mut r)?;
                return Ok(Some(head.with_bases(SavedBases { step1, step2 })));
            }
            ReadStage::Over => return Err(bad("payload", "the snapshot was read already".to_owned())),
        };
        self.at = r.at;
        self.stage = next;
        Ok(None)
    }
}

/// A snapshot read and checked, its deformer not yet built:
/// [`Deformer::from_bytes`] in two steps ([`DeformerSnapshot::read`], then
/// [`DeformerSnapshot::into_deformer`], each about half of the time), for a
/// caller that spreads the work over frames (the web editor does).
#[derive(Debug)]
pub struct DeformerSnapshot {
    mesh: Mesh,
    options: DeformOptions,
    stiffness: Vec<f64>,
    pins: Vec<Pin>,
    bases: SavedBases,
}

impl DeformerSnapshot {
    /// Decodes and checks the bytes of [`Deformer::to_bytes`] (the mesh is
    /// validated, the factors' values read).
    ///
    /// # Errors
    /// As [`Deformer::from_bytes`], for what can be seen without building.
    pub fn read(bytes: &[u8]) -> Result<Self, Error> {
        let payload = check_header(bytes)?;
        let mut r = Reader { bytes: payload, at: 0 };
        let head = read_head(&mut r)?;
        let step1 = read_step1(&mut r)?;
        let step2 = read_step2(&mut r)?;
        Ok(head.with_bases(SavedBases { step1, step2 }))
    }

    /// The deformer's rest mesh.
    pub fn mesh(&self) -> &Mesh {
        &self.mesh
    }

    /// The deformer, built from the snapshot without factoring.
    ///
    /// # Errors
    /// As [`Deformer::from_bytes`], for what shows when building.
    pub fn into_deformer(self) -> Result<Deformer, Error> {
        self.into_build().finish()
    }

    /// [`DeformerSnapshot::into_deformer`] in stages, one per
    /// [`DeformerBuild::step`] call, for a caller that spreads the work over
    /// frames.
    #[must_use]
    pub fn into_build(self) -> DeformerBuild {
        DeformerBuild::new(self)
    }

    /// What the staged build takes apart.
    pub(super) fn into_parts(self) -> (Mesh, DeformOptions, Vec<f64>, Vec<Pin>, SavedBases) {
        let Self { mesh, options, stiffness, pins, bases } = self;
        (mesh, options, stiffness, pins, bases)
    }
}

/// The last stage of a build from a snapshot: the saved stiffness (whose
/// weights the saved factors already carry: nothing is refactored) and pins.
///
/// # Errors
/// [`Error::BadSnapshot`] for pins that do not fit the mesh;
/// [`Error::OutOfMemory`] when the pin set's own factors do not fit.
pub(super) fn adopt_state(deformer: &mut Deformer, stiffness: &[f64], pins: &[Pin]) -> Result<(), Error> {
    if deformer.stiffness != stiffness {
        deformer.take_stiffness(stiffness);
    }
    deformer.set_pins(pins).map_err(|e| match e {
        e @ Error::OutOfMemory { .. } => e,
        e => bad("pins", e.to_string()),
    })
}

/// What a snapshot holds before its factors.
#[derive(Debug)]
struct Head {
    mesh: Mesh,
    options: DeformOptions,
    stiffness: Vec<f64>,
    pins: Vec<Pin>,
}

impl Head {
    fn with_bases(self, bases: SavedBases) -> DeformerSnapshot {
        let Self { mesh, options, stiffness, pins } = self;
        DeformerSnapshot { mesh, options, stiffness, pins, bases }
    }
}

/// The options, mesh (validated), stiffness and pins.
fn read_head(r: &mut Reader<'_>) -> Result<Head, Error> {
    let options = read_options(r)?;
    let vertex_count = r.count("mesh vertices", 16)?;
    let positions = r.f64_run("mesh vertices", 2 * vertex_count, |p: [f64; 2]| DVec2::new(p[0], p[1]))?;
    let triangle_count = r.count("mesh triangles", 12)?;
    let mut triangles = Vec::with_capacity(triangle_count);
    for _ in 0..triangle_count {
        triangles.push([r.u32("mesh triangles")?, r.u32("mesh triangles")?, r.u32("mesh triangles")?]);
    }
    let mesh = Mesh::new(positions, triangles).map_err(|e| bad("mesh", e.to_string()))?;
    let stiffness = r.f64s("stiffness")?;
    crate::starch::validate_stiffness(&stiffness, mesh.vertex_count()).map_err(|e| bad("stiffness", e.to_string()))?;
    let pin_count = r.count("pins", 2)?;
    let mut pins = Vec::with_capacity(pin_count);
    for _ in 0..pin_count {
        pins.push(read_pin(r)?);
    }
    Ok(Head { mesh, options, stiffness, pins })
}

fn read_step1(r: &mut Reader<'_>) -> Result<SavedFactor<Complex<f64>>, Error> {
    let (permutation, kind, count) = read_factor(r, "step-1 factor", 16)?;
    let values = r.f64_run("step-1 factor", 2 * count, |z: [f64; 2]| Complex::new(z[0], z[1]))?;
    Ok(SavedFactor { permutation, kind, values })
}

/// The step-2 factor, the last part: no byte may follow it.
fn read_step2(r: &mut Reader<'_>) -> Result<SavedFactor<f64>, Error> {
    let (permutation, kind, count) = read_factor(r, "step-2 factor", 8)?;
    let values = r.f64_run("step-2 factor", count, |v: [f64; 1]| v[0])?;
    if r.at != r.bytes.len() {
        return Err(bad("payload", format!("{} bytes after the last part", r.bytes.len() - r.at)));
    }
    Ok(SavedFactor { permutation, kind, values })
}

fn bad(part: &'static str, message: String) -> Error {
    Error::BadSnapshot { part, message }
}

/// The payload of a snapshot whose header is right and whose checksum
/// matches.
fn check_header(bytes: &[u8]) -> Result<&[u8], Error> {
    let header = |message: &str| bad("header", message.to_owned());
    if bytes.len() < HEADER_LEN {
        return Err(header(&format!("{} bytes, fewer than a header's {HEADER_LEN}", bytes.len())));
    }
    let word = |at: usize| u64::from_le_bytes(bytes[at..at + 8].try_into().unwrap_or([0; 8]));
    if &bytes[..8] != MAGIC {
        return Err(header("not a deformer snapshot (wrong first bytes)"));
    }
    let version = u32::from_le_bytes(bytes[8..12].try_into().unwrap_or([0; 4]));
    if version != SNAPSHOT_VERSION {
        return Err(header(&format!("version {version}, this build reads version {SNAPSHOT_VERSION}")));
    }
    let payload = &bytes[HEADER_LEN..];
    let length = word(12);
    if length != payload.len() as u64 {
        return Err(header(&format!("says {length} bytes follow, but {} do (truncated?)", payload.len())));
    }
    if checksum(payload) != word(20) {
        return Err(bad("payload", "the checksum does not match: the bytes are damaged".to_owned()));
    }
    Ok(payload)
}

/// A 64-bit checksum of `bytes`: four lanes of 8-byte words, each folded in
/// by a xor and a multiplication by an odd constant (both invertible, so a
/// change in any one word always changes the result), mixed at the end
/// with the length. Four independent lanes keep it near memory speed
/// (measured in `docs/performance.md`); it detects damage, it is no
/// cryptographic hash.
fn checksum(bytes: &[u8]) -> u64 {
    const K: u64 = 0x9E37_79B9_7F4A_7C15;
    let mut lanes = [0x243F_6A88_85A3_08D3_u64, 0x1319_8A2E_0370_7344, 0xA409_3822_299F_31D0, 0x082E_FA98_EC4E_6C89];
    let fold = |h: u64, word: u64| (h ^ word).wrapping_mul(K).rotate_left(31);
    let mut blocks = bytes.chunks_exact(32);
    for block in &mut blocks {
        for (lane, word) in lanes.iter_mut().zip(block.chunks_exact(8)) {
            *lane = fold(*lane, u64::from_le_bytes(word.try_into().unwrap_or([0; 8])));
        }
    }
    let mut tail = [0u8; 32];
    let rest = blocks.remainder();
    tail[..rest.len()].copy_from_slice(rest);
    for (lane, word) in lanes.iter_mut().zip(tail.chunks_exact(8)) {
        *lane = fold(*lane, u64::from_le_bytes(word.try_into().unwrap_or([0; 8])));
    }
    let mut h = bytes.len() as u64;
    for lane in lanes {
        h = fold(h, lane);
    }
    h ^ (h >> 29)
}

/// Little-endian output.
#[derive(Default)]
struct Writer {
    bytes: Vec<u8>,
}

impl Writer {
    fn u8(&mut self, v: u8) {
        self.bytes.push(v);
    }
    fn u32(&mut self, v: u32) {
        self.bytes.extend_from_slice(&v.to_le_bytes());
    }
    fn u64(&mut self, v: u64) {
        self.bytes.extend_from_slice(&v.to_le_bytes());
    }
    fn f64(&mut self, v: f64) {
        self.bytes.extend_from_slice(&v.to_le_bytes());
    }
    /// A count, then the values.
    fn f64s(&mut self, values: &[f64]) {
        self.u64(values.len() as u64);
        self.f64_run(values.iter().copied(), values.len());
    }
    /// `count` values, written into bytes made room for at once (a loop the
    /// compiler turns into plain copies: the factors are 200 MB at 100k).
    fn f64_run(&mut self, values: impl Iterator<Item = f64>, count: usize) {
        let start = self.bytes.len();
        self.bytes.resize(start + 8 * count, 0);
        for (out, v) in self.bytes[start..].chunks_exact_mut(8).zip(values) {
            out.copy_from_slice(&v.to_le_bytes());
        }
    }
}

/// Little-endian input that names the part it was reading when it ran out.
struct Reader<'a> {
    bytes: &'a [u8],
    at: usize,
}

impl Reader<'_> {
    fn take<const N: usize>(&mut self, part: &'static str) -> Result<[u8; N], Error> {
        let left = self.bytes.len() - self.at;
        let Some(slice) = self.bytes.get(self.at..self.at + N) else {
            return Err(bad(part, format!("truncated: {N} more bytes needed, {left} left")));
        };
        self.at += N;
        Ok(slice.try_into().unwrap_or([0; N]))
    }
    fn u8(&mut self, part: &'static str) -> Result<u8, Error> {
        Ok(self.take::<1>(part)?[0])
    }
    fn u32(&mut self, part: &'static str) -> Result<u32, Error> {
        Ok(u32::from_le_bytes(self.take(part)?))
    }
    fn u64(&mut self, part: &'static str) -> Result<u64, Error> {
        Ok(u64::from_le_bytes(self.take(part)?))
    }
    fn f64(&mut self, part: &'static str) -> Result<f64, Error> {
        Ok(f64::from_le_bytes(self.take(part)?))
    }
    /// A count of items of at least `item_bytes` each: refused when the
    /// bytes left cannot hold them, so that nothing larger than the input
    /// is ever allocated.
    fn count(&mut self, part: &'static str, item_bytes: usize) -> Result<usize, Error> {
        let count = self.u64(part)?;
        let left = (self.bytes.len() - self.at) as u64;
        if count.saturating_mul(item_bytes as u64) > left {
            return Err(bad(part, format!("{count} items of {item_bytes} bytes, but {left} bytes left")));
        }
        // Fits in usize: it is at most the length of a slice.
        Ok(usize::try_from(count).unwrap_or(usize::MAX))
    }
    fn f64s(&mut self, part: &'static str) -> Result<Vec<f64>, Error> {
        let count = self.count(part, 8)?;
        self.f64_run(part, count, |v: [f64; 1]| v[0])
    }
    /// `count` values read in groups of `N` (a point, a complex number), each
    /// made into an item by `item`; checked against the bytes left once.
    fn f64_run<const N: usize, T>(
        &mut self,
        part: &'static str,
        count: usize,
        item: impl Fn([f64; N]) -> T,
    ) -> Result<Vec<T>, Error> {
        let left = self.bytes.len() - self.at;
        let end = count.checked_mul(8).and_then(|len| self.at.checked_add(len));
        let Some(bytes) = end.and_then(|end| self.bytes.get(self.at..end)) else {
            return Err(bad(part, format!("truncated: {count} values needed, {left} bytes left")));
        };
        self.at += bytes.len();
        let value = |b: &[u8]| f64::from_le_bytes(b.try_into().unwrap_or([0; 8]));
        // A factor's values are most of a snapshot (gigabytes at half a
        // million vertices): where memory is short (a browser tab), an error
        // rather than the abort of a failed allocation.
        let mut items = Vec::new();
        if items.try_reserve_exact(count / N).is_err() {
            return Err(Error::OutOfMemory { bytes: bytes.len() as u64, limit: None });
        }
        items.extend(
            bytes.chunks_exact(8 * N).map(|group| item(std::array::from_fn(|i| value(&group[8 * i..8 * i + 8])))),
        );
        Ok(items)
    }
}

fn write_options(w: &mut Writer, options: &DeformOptions) {
    w.f64(options.handle_weight);
    w.u8(match options.ordering {
        FactorOrdering::Automatic => 0,
        FactorOrdering::MinimumDegree => 1,
        FactorOrdering::NestedDissection => 2,
        FactorOrdering::Natural => 3,
    });
    w.u64(options.max_low_rank_handles as u64);
    w.u64(match options.threads {
        Threads::Automatic => 0,
        Threads::Count(count) => count.get() as u64,
    });
    w.u8(match options.mode {
        DeformMode::Distort => 0,
        DeformMode::Normal => 1,
        DeformMode::Rigid => 2,
    });
    w.u64(options.rigid_iterations as u64);
    match options.memory_limit {
        None => w.u8(0),
        Some(limit) => {
            w.u8(1);
            w.u64(limit);
        }
    }
}

fn read_options(r: &mut Reader<'_>) -> Result<DeformOptions, Error> {
    const PART: &str = "options";
    let handle_weight = r.f64(PART)?;
    let ordering = match r.u8(PART)? {
        0 => FactorOrdering::Automatic,
        1 => FactorOrdering::MinimumDegree,
        2 => FactorOrdering::NestedDissection,
        3 => FactorOrdering::Natural,
        other => return Err(bad(PART, format!("unknown ordering {other}"))),
    };
    let max_low_rank_handles =
        usize::try_from(r.u64(PART)?).map_err(|_| bad(PART, "too many low-rank handles".into()))?;
    let threads = match r.u64(PART)? {
        0 => Threads::Automatic,
        count => Threads::Count(
            usize::try_from(count).ok().and_then(std::num::NonZeroUsize::new).unwrap_or(std::num::NonZeroUsize::MIN),
        ),
    };
    let mode = match r.u8(PART)? {
        0 => DeformMode::Distort,
        1 => DeformMode::Normal,
        2 => DeformMode::Rigid,
        other => return Err(bad(PART, format!("unknown mode {other}"))),
    };
    let rigid_iterations = usize::try_from(r.u64(PART)?).map_err(|_| bad(PART, "too many rigid iterations".into()))?;
    let memory_limit = match r.u8(PART)? {
        0 => None,
        1 => Some(r.u64(PART)?),
        other => return Err(bad(PART, format!("unknown memory limit tag {other}"))),
    };
    let options =
        DeformOptions { handle_weight, ordering, max_low_rank_handles, threads, mode, rigid_iterations, memory_limit };
    options.validate().map_err(|e| bad(PART, e.to_string()))?;
    Ok(options)
}

fn write_pin(w: &mut Writer, pin: &Pin) {
    w.u8(match pin.kind {
        PinKind::Position => 0,
        PinKind::Advanced => 1,
        PinKind::Bend => 2,
    });
    match pin.handle {
        Handle::Vertex(v) => {
            w.u8(0);
            w.u32(v);
        }
        Handle::Point { triangle, bary } => {
            w.u8(1);
            w.u32(triangle);
            bary.iter().for_each(|&b| w.f64(b));
        }
    }
}

fn read_pin(r: &mut Reader<'_>) -> Result<Pin, Error> {
    const PART: &str = "pins";
    let kind = match r.u8(PART)? {
        0 => PinKind::Position,
        1 => PinKind::Advanced,
        2 => PinKind::Bend,
        other => return Err(bad(PART, format!("unknown pin kind {other}"))),
    };
    let handle = match r.u8(PART)? {
        0 => Handle::Vertex(r.u32(PART)?),
        1 => Handle::Point { triangle: r.u32(PART)?, bary: [r.f64(PART)?, r.f64(PART)?, r.f64(PART)?] },
        other => return Err(bad(PART, format!("unknown handle type {other}"))),
    };
    Ok(Pin { handle, kind })
}

/// A factor's header: its layout, ordering and value count (the values
/// follow, written by the caller).
fn write_factor<T>(w: &mut Writer, factor: FactorParts<'_, T>) {
    w.u8(if factor.kind == FactorKind::Supernodal { 1 } else { 0 });
    w.u64(factor.permutation.len() as u64);
    factor.permutation.iter().for_each(|&p| w.u32(p as u32));
    w.u64(factor.values.len() as u64);
}

/// A factor's header, its value count checked against the bytes left for
/// values of `value_bytes` each.
fn read_factor(
    r: &mut Reader<'_>,
    part: &'static str,
    value_bytes: usize,
) -> Result<(Vec<usize>, FactorKind, usize), Error> {
    let kind = match r.u8(part)? {
        0 => FactorKind::Simplicial,
        1 => FactorKind::Supernodal,
        other => return Err(bad(part, format!("unknown layout {other}"))),
    };
    let n = r.count(part, 4)?;
    let mut permutation = Vec::with_capacity(n);
    for _ in 0..n {
        permutation.push(r.u32(part)? as usize);
    }
    let count = r.count(part, value_bytes)?;
    Ok((permutation, kind, count))
}

#[cfg(test)]
mod tests;
