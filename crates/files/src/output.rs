//! What a command writes, written so that nothing is destroyed or half-written:
//!
//! * every output is declared before any work, and refused (exit 2) when it names one of the
//!   command's inputs or another of its outputs, is a folder, or cannot be written;
//! * each output is staged in a temporary file (`.navfield-PID-N.tmp`) beside it, and
//!   [`OutputSet::commit`] renames them all into place only when every one was staged: a write
//!   error (a full disk) leaves none of them;
//! * an output that is not a regular file (`/dev/null`, a FIFO, a terminal) is written into,
//!   never replaced;
//! * an output that is a symbolic link, live or dangling, is written where the link leads;
//!   the link stays;
//! * the temporary files are listed in one registry, so an interrupted run can remove them
//!   ([`remove_temporaries`], called by the binary on SIGINT, SIGTERM and SIGHUP).

use std::collections::BTreeSet;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::sync::atomic::{AtomicU64, Ordering};

use sha2::{Digest, Sha256};

use crate::error::{Error, Result};

/// The temporary files that exist now, so that a signal can remove them.
static TEMPORARIES: Mutex<BTreeSet<PathBuf>> = Mutex::new(BTreeSet::new());
static COUNTER: AtomicU64 = AtomicU64::new(0);

/// Removes every temporary file navfield has open: for the binary's signal handler.
pub fn remove_temporaries() {
    // A poisoned lock still holds the list: a panic elsewhere must not keep the files.
    let list = TEMPORARIES.lock().unwrap_or_else(|e| e.into_inner());
    for p in list.iter() {
        let _ = std::fs::remove_file(p);
    }
}

/// A temporary file that is removed when dropped, unless it was renamed into place.
struct Temporary {
    path: PathBuf,
}

impl Temporary {
    /// Creates a new, empty temporary file in `dir`. It is registered and created under the
    /// list's lock, so a signal's cleanup (which takes the lock) either runs before the file
    /// exists or sees it: it can never remove the name just before the file is made.
    fn create(dir: &Path) -> std::io::Result<(Temporary, std::fs::File)> {
        let mut list = TEMPORARIES.lock().unwrap_or_else(|e| e.into_inner());
        loop {
            let n = COUNTER.fetch_add(1, Ordering::Relaxed);
            let path = dir.join(format!(".navfield-{}-{n}.tmp", std::process::id()));
            match std::fs::OpenOptions::new().write(true).create_new(true).open(&path) {
                Ok(f) => {
                    list.insert(path.clone());
                    return Ok((Temporary { path }, f));
                }
                // The file there is someone else's: try the next name.
                Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => {}
                Err(e) => return Err(e),
            }
        }
    }

    /// Renames the file to `to`; it is no longer temporary.
    fn persist(self, to: &Path) -> std::io::Result<()> {
        std::fs::rename(&self.path, to)?;
        TEMPORARIES.lock().unwrap_or_else(|e| e.into_inner()).remove(&self.path);
        std::mem::forget(self);
        Ok(())
    }
}

impl Drop for Temporary {
    fn drop(&mut self) {
        let _ = std::fs::remove_file(&self.path);
        TEMPORARIES.lock().unwrap_or_else(|e| e.into_inner()).remove(&self.path);
    }
}

/// `path` with `suffix` appended to its file name.
pub fn with_suffix(path: &Path, suffix: &str) -> PathBuf {
    let mut s = path.as_os_str().to_owned();
    s.push(suffix);
    PathBuf::from(s)
}

/// The manifest beside a data file (CSV): `FILE.json`.
pub fn manifest_path(file: &Path) -> PathBuf {
    with_suffix(file, ".json")
}

/// The folder a path's file lives in.
fn folder(path: &Path) -> &Path {
    match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    }
}

/// Most links followed before a path counts as a loop (Linux's own limit).
const MAX_LINKS: usize = 40;

/// The file a path names once its symbolic links are followed, whether or not that file
/// exists: an output through a link is written where the link leads, live or dangling
/// alike (as the shell's `>` does), and the link stays. A loop is refused.
fn through_links(path: &Path) -> Result<PathBuf> {
    let mut at = path.to_path_buf();
    for _ in 0..MAX_LINKS {
        match std::fs::symlink_metadata(&at) {
            Ok(m) if m.file_type().is_symlink() => {
                let to = std::fs::read_link(&at).map_err(|e| Error::io(path, e))?;
                at = if to.is_absolute() { to } else { folder(&at).join(to) };
            }
            _ => return Ok(at),
        }
    }
    Err(Error::io(path, "too many levels of symbolic links"))
}

/// Where a path leads: its canonical form (links resolved; for a file that does not exist yet,
/// its folder's canonical form and its name) and, for an existing file, the device and inode,
/// so that hard links are recognized too.
#[derive(Clone, Debug)]
struct Place {
    canonical: PathBuf,
    inode: Option<(u64, u64)>,
}

impl Place {
    fn of(path: &Path) -> Place {
        // A loop of links leads nowhere; `check_writable` refuses it as an output.
        let target = through_links(path).unwrap_or_else(|_| path.to_path_buf());
        let canonical = std::fs::canonicalize(&target).unwrap_or_else(|_| {
            let dir =
                std::fs::canonicalize(folder(&target)).unwrap_or_else(|_| folder(&target).to_path_buf());
            match target.file_name() {
                Some(name) => dir.join(name),
                None => path.to_path_buf(),
            }
        });
        Place { canonical, inode: inode(path) }
    }

    fn same(&self, other: &Place) -> bool {
        self.canonical == other.canonical || (self.inode.is_some() && self.inode == other.inode)
    }
}

#[cfg(unix)]
fn inode(path: &Path) -> Option<(u64, u64)> {
    use std::os::unix::fs::MetadataExt;
    std::fs::metadata(path).ok().map(|m| (m.dev(), m.ino()))
}

#[cfg(not(unix))]
fn inode(_path: &Path) -> Option<(u64, u64)> {
    None
}

/// True when `path` exists and is neither a regular file nor a folder: a device, a FIFO, a
/// socket. Such an output is written into, never replaced.
pub fn is_special(path: &Path) -> bool {
    std::fs::metadata(path).is_ok_and(|m| !m.is_file() && !m.is_dir())
}

/// Checks before the work starts that `path` can be written, so a long run does not end in
/// a refused output.
pub fn check_writable(path: &Path) -> Result<()> {
    if path.as_os_str().is_empty() {
        return Err(Error::input("an output path is empty"));
    }
    if path.is_dir() {
        return Err(Error::io(path, "is a folder"));
    }
    if is_special(path) {
        // Opening a FIFO would wait for its reader (and end that reader's stream): it is
        // opened once, at commit, before any file is renamed into place.
        return Ok(());
    }
    let target = through_links(path)?;
    let dir = folder(&target);
    if !dir.is_dir() {
        return Err(Error::io(path, "the folder does not exist"));
    }
    Temporary::create(dir).map(drop).map_err(|e| Error::io(path, format!("cannot write here: {e}")))
}

struct Declared {
    flag: String,
    path: PathBuf,
    place: Place,
}

enum Staged {
    /// A regular file, renamed into place at commit.
    File { tmp: Temporary, to: PathBuf },
    /// A device or FIFO: the bytes are copied into it at commit.
    Special { tmp: Temporary, to: PathBuf },
}

/// The outputs of one command, committed all together or not at all.
#[derive(Default)]
pub struct OutputSet {
    inputs: Vec<Declared>,
    outputs: Vec<Declared>,
    staged: Vec<Staged>,
}

impl OutputSet {
    /// An empty set: nothing declared, nothing staged.
    pub fn new() -> OutputSet {
        OutputSet::default()
    }

    /// Names an input of the command (`what` says which, e.g. "the world file"), so that no
    /// output may replace it.
    pub fn input(&mut self, what: &str, path: &Path) {
        self.inputs.push(Declared {
            flag: what.to_string(),
            path: path.to_path_buf(),
            place: Place::of(path),
        });
    }

    /// Declares an output, before any work: refused when it is an input, another output, a
    /// folder, or cannot be written. `flag` names it in messages (e.g. "--plot").
    pub fn declare(&mut self, flag: &str, path: &Path) -> Result<()> {
        check_writable(path)?;
        let place = Place::of(path);
        if let Some(i) = self.inputs.iter().find(|i| i.place.same(&place)) {
            return Err(Error::input(format!(
                "{flag} {} is {} ({}): an output would replace it",
                path.display(),
                i.flag,
                i.path.display()
            )));
        }
        // Special files (/dev/null) may take several outputs: nothing is replaced there.
        if !is_special(path)
            && let Some(o) = self.outputs.iter().find(|o| o.place.same(&place))
        {
            return Err(Error::input(format!(
                "{flag} {} and {} {} are the same file: each output needs its own",
                path.display(),
                o.flag,
                o.path.display()
            )));
        }
        self.outputs.push(Declared { flag: flag.to_string(), path: path.to_path_buf(), place });
        Ok(())
    }

    /// Declares a data file and, unless it is a device or FIFO, its manifest `FILE.json`.
    pub fn declare_with_manifest(&mut self, flag: &str, path: &Path) -> Result<()> {
        self.declare(flag, path)?;
        if !is_special(path) {
            self.declare(&format!("{flag}'s manifest"), &manifest_path(path))?;
        }
        Ok(())
    }

    /// Stages a data file with `fill` and its manifest `FILE.json`: `record` with the file's
    /// name and SHA-256 added (no manifest for a device or FIFO).
    pub fn write_with_manifest(
        &mut self,
        path: &Path,
        record: serde_json::Value,
        fill: impl FnOnce(&mut dyn Write) -> std::io::Result<()>,
    ) -> Result<()> {
        let sha256 = self.write_hashed(path, fill)?;
        if is_special(path) {
            return Ok(());
        }
        let mut record = record;
        if let serde_json::Value::Object(m) = &mut record {
            let file = path.file_name().map(|f| f.to_string_lossy().into_owned()).unwrap_or_default();
            m.insert("file".into(), file.into());
            m.insert("sha256".into(), sha256.into());
        }
        self.write_json(&manifest_path(path), &record)
    }

    /// True when `path` was declared.
    pub fn is_declared(&self, path: &Path) -> bool {
        self.outputs.iter().any(|o| o.path == path)
    }

    /// Stages the output `path` (declared before) with `fill`; nothing is in place until
    /// `commit`.
    pub fn write(
        &mut self,
        path: &Path,
        fill: impl FnOnce(&mut dyn Write) -> std::io::Result<()>,
    ) -> Result<()> {
        if !self.is_declared(path) {
            return Err(Error::internal(format!("{}: written without being declared", path.display())));
        }
        let special = is_special(path);
        // Through a symbolic link, the file it names is replaced, not the link (so that
        // `--out /dev/stdout > file` writes the file and leaves /dev/stdout alone), whether
        // that file exists yet or not.
        let to = if special { path.to_path_buf() } else { through_links(path)? };
        let dir = if special { std::env::temp_dir() } else { folder(&to).to_path_buf() };
        let (tmp, mut file) = Temporary::create(&dir)
            .map_err(|e| Error::io(path, format!("cannot create a file here: {e}")))?;
        {
            let mut w = std::io::BufWriter::new(&mut file);
            fill(&mut w).map_err(|e| Error::io(path, e))?;
            w.flush().map_err(|e| Error::io(path, e))?;
        }
        file.sync_all().map_err(|e| Error::io(path, e))?;
        // Temporary files are private; a finished output gets the usual permissions.
        #[cfg(unix)]
        {
            use std::os::unix::fs::PermissionsExt;
            let _ = file.set_permissions(std::fs::Permissions::from_mode(0o644));
        }
        self.staged.push(if special { Staged::Special { tmp, to } } else { Staged::File { tmp, to } });
        Ok(())
    }

    /// Stages `path` as `write` does and returns the SHA-256 of its bytes, for a manifest.
    pub fn write_hashed(
        &mut self,
        path: &Path,
        fill: impl FnOnce(&mut dyn Write) -> std::io::Result<()>,
    ) -> Result<String> {
        let mut digest = String::new();
        self.write(path, |w| {
            let mut h = Hashing { inner: w, hash: Sha256::new() };
            fill(&mut h)?;
            digest = hex(&h.hash.finalize());
            Ok(())
        })?;
        Ok(digest)
    }

    /// Stages an image as PNG, with `provenance` as an iTXt chunk.
    pub fn write_png(
        &mut self,
        path: &Path,
        img: &image::RgbImage,
        provenance: &serde_json::Value,
    ) -> Result<()> {
        self.write(path, |w| encode_png(w, img, None, provenance))
    }

    /// `write_png` of a figure that prints at `dpi` pixels per inch (its pHYs chunk).
    pub fn write_png_at(
        &mut self,
        path: &Path,
        img: &image::RgbImage,
        dpi: f64,
        provenance: &serde_json::Value,
    ) -> Result<()> {
        self.write(path, |w| encode_png(w, img, Some(dpi), provenance))
    }

    /// Stages a value as pretty JSON.
    pub fn write_json(&mut self, path: &Path, value: &serde_json::Value) -> Result<()> {
        self.write(path, |w| {
            serde_json::to_writer_pretty(&mut *w, value).map_err(std::io::Error::other)?;
            writeln!(w)
        })
    }

    /// Stages an array as `.npy` (loadable by numpy and Julia's NPZ); returns its SHA-256.
    pub fn write_npy<T: npyz::AutoSerialize + Copy>(
        &mut self,
        path: &Path,
        data: &[T],
        shape: &[u64],
    ) -> Result<String> {
        self.write_npy_from(path, data.iter().copied(), shape)
    }

    /// `write_npy` of an array made as it is written, never held whole.
    pub fn write_npy_from<T: npyz::AutoSerialize>(
        &mut self,
        path: &Path,
        data: impl IntoIterator<Item = T>,
        shape: &[u64],
    ) -> Result<String> {
        self.write_hashed(path, |w| encode_npy(w, data, shape))
    }

    /// Puts every staged output in place. Devices and FIFOs are written first, since only
    /// they can fail for lack of room now; renames follow. Returns the paths, in the order
    /// they were staged.
    pub fn commit(self) -> Result<Vec<PathBuf>> {
        let mut written = Vec::with_capacity(self.staged.len());
        let (special, files): (Vec<Staged>, Vec<Staged>) =
            self.staged.into_iter().partition(|s| matches!(s, Staged::Special { .. }));
        for s in special {
            let Staged::Special { tmp, to } = s else { continue };
            let mut from = std::fs::File::open(&tmp.path).map_err(|e| Error::io(&to, e))?;
            let mut into =
                std::fs::OpenOptions::new().write(true).open(&to).map_err(|e| Error::io(&to, e))?;
            std::io::copy(&mut from, &mut into).map_err(|e| Error::io(&to, e))?;
            into.flush().map_err(|e| Error::io(&to, e))?;
            written.push(to);
        }
        for s in files {
            let Staged::File { tmp, to } = s else { continue };
            tmp.persist(&to).map_err(|e| Error::io(&to, e))?;
            written.push(to);
        }
        Ok(written)
    }
}

/// A writer that hashes what passes through it.
struct Hashing<'a> {
    inner: &'a mut dyn Write,
    hash: Sha256,
}

impl Write for Hashing<'_> {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        let n = self.inner.write(buf)?;
        self.hash.update(&buf[..n]);
        Ok(n)
    }
    fn flush(&mut self) -> std::io::Result<()> {
        self.inner.flush()
    }
}

fn hex(digest: &[u8]) -> String {
    digest.iter().map(|b| format!("{b:02x}")).collect()
}

/// The SHA-256 of a file's bytes, read in pieces.
pub fn file_sha256(path: &Path) -> Result<String> {
    use std::io::Read;
    let mut f = std::fs::File::open(path).map_err(|e| Error::io(path, e))?;
    let mut hash = Sha256::new();
    let mut buf = vec![0u8; 1 << 16];
    loop {
        let n = f.read(&mut buf).map_err(|e| Error::io(path, e))?;
        if n == 0 {
            return Ok(hex(&hash.finalize()));
        }
        hash.update(&buf[..n]);
    }
}

/// The `.npy` bytes of an array of `shape` (C order), made as they are written.
pub fn encode_npy<T: npyz::AutoSerialize>(
    w: &mut dyn Write,
    data: impl IntoIterator<Item = T>,
    shape: &[u64],
) -> std::io::Result<()> {
    use npyz::WriterBuilder;
    let mut npy = npyz::WriteOptions::<T>::new().default_dtype().shape(shape).writer(w).begin_nd()?;
    npy.extend(data)?;
    npy.finish()
}

/// PNG bytes of `img`, with navfield's provenance in an iTXt chunk (keyword
/// `navfield-provenance`) and `Software` in a tEXt chunk.
pub fn encode_png(
    w: &mut dyn Write,
    img: &image::RgbImage,
    dpi: Option<f64>,
    provenance: &serde_json::Value,
) -> std::io::Result<()> {
    let mut enc = png::Encoder::new(w, img.width(), img.height());
    enc.set_color(png::ColorType::Rgb);
    enc.set_depth(png::BitDepth::Eight);
    if let Some(dpi) = dpi {
        // pHYs counts pixels per metre.
        let ppm = (dpi / 0.0254).round() as u32;
        enc.set_pixel_dims(Some(png::PixelDimensions { xppu: ppm, yppu: ppm, unit: png::Unit::Meter }));
    }
    enc.add_text_chunk("Software".into(), format!("navfield {}", env!("CARGO_PKG_VERSION")))
        .map_err(std::io::Error::other)?;
    enc.add_itxt_chunk("navfield-provenance".into(), provenance.to_string())
        .map_err(std::io::Error::other)?;
    let mut writer = enc.write_header().map_err(std::io::Error::other)?;
    writer.write_image_data(img.as_raw()).map_err(std::io::Error::other)?;
    writer.finish().map_err(std::io::Error::other)
}
