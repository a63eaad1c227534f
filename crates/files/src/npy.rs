//! Reading `.npy` arrays, the one reader every input array goes through (points, a tile's
//! arrays): a header that does not parse is one line naming the file, the header's dtype,
//! shape and order are what callers check against what they expect, and the values come
//! back in C order whatever `fortran_order` says.

use std::io::Read;

use npyz::{NpyFile, Order};

use crate::error::{Error, Result};

/// The longest message a header error keeps: enough to say what is wrong.
const MAX_MESSAGE: usize = 200;

/// A `.npy` file whose header has been read; `source` names it in errors.
pub struct Npy<R: Read> {
    file: NpyFile<R>,
    source: String,
}

/// What every `.npy` file starts with.
const MAGIC: &[u8] = b"\x93NUMPY";

/// The longest header read: numpy's own limit (`max_header_size`). A header describes a
/// dtype, an order and a shape, in well under a hundred characters.
const MAX_HEADER: usize = 10_000;

/// The reader of a file whose header this module has read: those bytes, then the rest.
type Rest<R> = std::io::Chain<std::io::Cursor<Vec<u8>>, R>;

/// Reads the header of the `.npy` array `reader` yields. The header is checked first
/// against the one form it takes (`check_header`), because the parser's grammar backtracks
/// without bound on some malformed dicts (fuzzing found a 4 kB header that took minutes);
/// the parser's own messages span several lines (a caret under the column): they are cut
/// to one.
pub fn open<R: Read>(mut reader: R, source: &str) -> Result<Npy<Rest<R>>> {
    let bad = |why: String| Error::input(format!("{source}: not a .npy file ({why})"));
    let mut head = vec![0u8; 10];
    let cut = |e: std::io::Error| bad(format!("cut before the end of its header: {e}"));
    reader.read_exact(&mut head).map_err(cut)?;
    if &head[..6] != MAGIC {
        return Err(bad("it does not start with the .npy magic bytes".into()));
    }
    let len = match head[6] {
        1 => usize::from(u16::from_le_bytes([head[8], head[9]])),
        2 | 3 => {
            head.resize(12, 0);
            reader.read_exact(&mut head[10..]).map_err(cut)?;
            u32::from_le_bytes([head[8], head[9], head[10], head[11]]) as usize
        }
        v => return Err(bad(format!("format version {v}.{}, not 1, 2 or 3", head[7]))),
    };
    if len > MAX_HEADER {
        return Err(bad(format!("a header of {len} bytes, over {MAX_HEADER}")));
    }
    let start = head.len();
    head.resize(start + len, 0);
    reader.read_exact(&mut head[start..]).map_err(cut)?;
    check_header(&head[start..]).map_err(|why| bad(format!("its header {why}")))?;
    let file =
        NpyFile::new(std::io::Cursor::new(head).chain(reader)).map_err(|e| bad(one_line(&e.to_string())))?;
    // The element count is the product of the shape, which the parser does not check for
    // overflow: such a header describes no array that exists.
    if file.shape().iter().try_fold(1u64, |n, &d| n.checked_mul(d)).is_none() {
        return Err(bad(format!("its shape {:?} has more elements than any file holds", file.shape())));
    }
    Ok(Npy { file, source: source.to_string() })
}

/// Checks, in one pass, that `header` has the form of a `.npy` header: a dict of quoted
/// keys whose values are quoted strings, `True`, `False` or tuples of integers, then blanks.
/// Structured dtypes (a list for `descr`) do not pass: no navfield input has one. What the
/// keys and values mean is the parser's to check.
fn check_header(header: &[u8]) -> std::result::Result<(), String> {
    let mut at = 0;
    let blanks = |at: &mut usize| {
        while header.get(*at).is_some_and(|c| c.is_ascii_whitespace()) {
            *at += 1;
        }
    };
    let eat = |at: &mut usize, c: u8| {
        if header.get(*at) == Some(&c) {
            *at += 1;
            true
        } else {
            false
        }
    };
    let wrong =
        |at: usize, what: &str| format!("is not a dict of dtype, order and shape ({what} at byte {at})");
    let string = |at: &mut usize| -> std::result::Result<(), String> {
        let Some(&quote) = header.get(*at).filter(|&&c| c == b'\'' || c == b'"') else {
            return Err(wrong(*at, "expected a quoted string"));
        };
        let end = header[*at + 1..].iter().position(|&c| c == quote || c == b'\\' || c == b'\n');
        match end.map(|e| (e, header[*at + 1 + e])) {
            Some((e, c)) if c == quote => {
                *at += e + 2;
                Ok(())
            }
            _ => Err(wrong(*at, "an unclosed or escaped string")),
        }
    };
    blanks(&mut at);
    if !eat(&mut at, b'{') {
        return Err(wrong(at, "expected '{'"));
    }
    loop {
        blanks(&mut at);
        if eat(&mut at, b'}') {
            break;
        }
        string(&mut at)?;
        blanks(&mut at);
        if !eat(&mut at, b':') {
            return Err(wrong(at, "expected ':'"));
        }
        blanks(&mut at);
        let rest = &header[at..];
        if rest.starts_with(b"True") || rest.starts_with(b"False") {
            at += if rest.starts_with(b"True") { 4 } else { 5 };
        } else if eat(&mut at, b'(') {
            loop {
                blanks(&mut at);
                if eat(&mut at, b')') {
                    break;
                }
                eat(&mut at, b'-');
                let digits = header[at..].iter().take_while(|c| c.is_ascii_digit()).count();
                if digits == 0 {
                    return Err(wrong(at, "expected an integer"));
                }
                at += digits;
                blanks(&mut at);
                if !eat(&mut at, b',') && header.get(at) != Some(&b')') {
                    return Err(wrong(at, "expected ',' or ')'"));
                }
            }
        } else {
            string(&mut at)?;
        }
        blanks(&mut at);
        if !eat(&mut at, b',') && header.get(at) != Some(&b'}') {
            return Err(wrong(at, "expected ',' or '}'"));
        }
    }
    blanks(&mut at);
    if at != header.len() {
        return Err(wrong(at, "more after the dict"));
    }
    Ok(())
}

impl<R: Read> Npy<R> {
    /// The element type as the header writes it, without quotes: `<f8`, `|u1`, ...
    pub fn descr(&self) -> String {
        self.file.dtype().descr().trim_matches('\'').to_string()
    }

    /// The shape the header states.
    pub fn shape(&self) -> &[u64] {
        self.file.shape()
    }

    /// Whether the values are stored in Fortran (column-major) order.
    pub fn fortran_order(&self) -> bool {
        self.file.order() == Order::Fortran
    }

    /// Refuses a header whose element type is not `descr` or whose shape is not `shape`,
    /// naming both; `what` says what the file was expected to hold.
    pub fn expect(&self, descr: &str, shape: &[u64], what: &str) -> Result<()> {
        if self.descr() != descr || self.shape() != shape {
            return Err(Error::input(format!(
                "{}: its header states dtype {} shape {:?}, expected {descr} {shape:?} for {what}",
                self.source,
                self.descr(),
                self.shape()
            )));
        }
        Ok(())
    }

    /// The values in C (row-major) order: a Fortran-order file's are reordered. A file with
    /// fewer values than its shape states, or of an element type `T` cannot be read from,
    /// is refused. `available` (where known) is how many bytes follow the header at most,
    /// so that a header claiming more values than the file holds is refused before reading.
    pub fn values<T: npyz::Deserialize + Copy>(self, available: Option<u64>) -> Result<Vec<T>> {
        let Npy { file, source } = self;
        let shape = file.shape().to_vec();
        let count = shape.iter().product::<u64>();
        let order = file.order();
        let descr = file.dtype().descr();
        let cut = || Error::input(format!("{source}: holds fewer values than its shape {shape:?} states"));
        // Every element takes at least one byte.
        if available.is_some_and(|bytes| count > bytes) {
            return Err(cut());
        }
        let reader = file.data::<T>().map_err(|_| {
            Error::input(format!(
                "{source}: values of dtype {} cannot be read as expected",
                descr.trim_matches('\'')
            ))
        })?;
        let data = reader.collect::<std::io::Result<Vec<T>>>().map_err(|_| cut())?;
        Ok(match order {
            Order::C => data,
            Order::Fortran => c_order(data, &shape),
        })
    }
}

/// The values of an array of `shape` stored in Fortran order, in C order.
fn c_order<T: Copy>(data: Vec<T>, shape: &[u64]) -> Vec<T> {
    if shape.len() < 2 {
        return data;
    }
    let dims: Vec<usize> = shape.iter().map(|&d| d as usize).collect();
    // C strides: the last axis is contiguous.
    let mut strides = vec![1usize; dims.len()];
    for a in (0..dims.len() - 1).rev() {
        strides[a] = strides[a + 1] * dims[a + 1];
    }
    let mut out = data.clone();
    for (j, &v) in data.iter().enumerate() {
        // Fortran order: the first axis is contiguous.
        let (mut rest, mut at) = (j, 0);
        for (d, s) in dims.iter().zip(&strides) {
            at += (rest % d) * s;
            rest /= d;
        }
        out[at] = v;
    }
    out
}

/// `message` on one line: its first line and any `= note` lines of a parser's report, with
/// control characters escaped, at most `MAX_MESSAGE` characters.
pub fn one_line(message: &str) -> String {
    let mut lines = message.lines().map(str::trim).filter(|l| !l.is_empty());
    let mut parts: Vec<&str> = lines.next().into_iter().collect();
    parts.extend(lines.filter_map(|l| l.strip_prefix("= ")));
    let joined = parts.join("; ");
    let words: Vec<&str> = joined.split_whitespace().collect();
    let text: String = words
        .join(" ")
        .chars()
        .map(|c| if c.is_control() { c.escape_default().to_string() } else { c.to_string() })
        .collect();
    if text.chars().count() > MAX_MESSAGE {
        text.chars().take(MAX_MESSAGE).chain("...".chars()).collect()
    } else {
        text
    }
}
