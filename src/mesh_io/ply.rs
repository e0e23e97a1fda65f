//! PLY reading for `Shape "plymesh" "string filename" "dragon.ply"`, after pbrt-v3's
//! `src/shapes/plymesh.cpp` (which reads through rply).

use std::fmt;
use std::path::Path;

use glam::{Vec2, Vec3};

use super::{MeshData, MeshError};

/// Reads the PLY file at `path` (ASCII, binary little- or big-endian) into a triangle mesh.
///
/// See the [module documentation](super) for which properties are used. Skipped faces (other
/// than triangles and quads) are reported in [`MeshData::warnings`].
///
/// # Errors
/// A [`MeshError`] naming `path` when the file cannot be read or is not a valid PLY mesh.
pub fn read_ply(path: &Path) -> Result<MeshData, MeshError> {
    let bytes = super::read_regular_file(path)
        .map_err(|err| MeshError::new(path, format!("cannot read PLY file: {err}")))?;
    read_ply_bytes(&bytes, path)
}

/// Parses a PLY file held in memory; `path_for_messages` only names it in errors.
///
/// # Errors
/// A [`MeshError`] when `bytes` is not a valid PLY mesh, with the line (ASCII) or byte offset
/// (binary) of the problem when known.
pub fn read_ply_bytes(bytes: &[u8], path_for_messages: &Path) -> Result<MeshData, MeshError> {
    parse(bytes).map_err(|message| MeshError::new(path_for_messages, message))
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Format {
    Ascii,
    BinaryLittleEndian,
    BinaryBigEndian,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum ScalarType {
    I8,
    U8,
    I16,
    U16,
    I32,
    U32,
    F32,
    F64,
}

impl ScalarType {
    fn from_name(name: &str) -> Option<Self> {
        Some(match name {
            "char" | "int8" => Self::I8,
            "uchar" | "uint8" => Self::U8,
            "short" | "int16" => Self::I16,
            "ushort" | "uint16" => Self::U16,
            "int" | "int32" => Self::I32,
            "uint" | "uint32" => Self::U32,
            "float" | "float32" => Self::F32,
            "double" | "float64" => Self::F64,
            _ => return None,
        })
    }

    fn size(self) -> usize {
        match self {
            Self::I8 | Self::U8 => 1,
            Self::I16 | Self::U16 => 2,
            Self::I32 | Self::U32 | Self::F32 => 4,
            Self::F64 => 8,
        }
    }

    fn is_integer(self) -> bool {
        !matches!(self, Self::F32 | Self::F64)
    }

    /// The type's name with "a" or "an", for messages.
    fn with_article(self) -> String {
        let name = self.name();
        let article = if name.starts_with('i') { "an" } else { "a" };
        format!("{article} {name}")
    }

    fn name(self) -> &'static str {
        match self {
            Self::I8 => "char",
            Self::U8 => "uchar",
            Self::I16 => "short",
            Self::U16 => "ushort",
            Self::I32 => "int",
            Self::U32 => "uint",
            Self::F32 => "float",
            Self::F64 => "double",
        }
    }
}

#[derive(Clone, Copy, Debug)]
enum PropertyKind {
    Scalar(ScalarType),
    List { count: ScalarType, item: ScalarType },
}

#[derive(Debug)]
struct Property {
    name: String,
    kind: PropertyKind,
}

#[derive(Debug)]
struct Element {
    name: String,
    count: u64,
    properties: Vec<Property>,
}

impl Element {
    fn property(&self, name: &str) -> Option<usize> {
        self.properties.iter().position(|p| p.name == name)
    }

    fn is_all_scalar(&self) -> bool {
        self.properties
            .iter()
            .all(|p| matches!(p.kind, PropertyKind::Scalar(_)))
    }

    /// The fewest body bytes one instance can take.
    fn min_instance_bytes(&self, format: Format) -> u64 {
        match format {
            // Each value is at least one character followed by a separator.
            Format::Ascii => 2 * self.properties.len() as u64,
            Format::BinaryLittleEndian | Format::BinaryBigEndian => self
                .properties
                .iter()
                .map(|p| match p.kind {
                    PropertyKind::Scalar(ty) => ty.size() as u64,
                    PropertyKind::List { count, .. } => count.size() as u64,
                })
                .sum(),
        }
    }
}

#[derive(Debug)]
struct Header {
    format: Format,
    elements: Vec<Element>,
    body_offset: usize,
    /// Bytes after the header.
    body_len: usize,
    /// Line number of the first body line (for ASCII messages).
    body_line: usize,
}

/// Where in the file a problem is: ASCII bodies and headers by line, binary bodies by byte.
#[derive(Clone, Copy, Debug)]
enum Location {
    Line(usize),
    Byte(usize),
}

impl fmt::Display for Location {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Line(line) => write!(f, "line {line}"),
            Self::Byte(offset) => write!(f, "byte offset {offset}"),
        }
    }
}

/// Quotes at most 40 characters of file text for a message, so hostile input cannot make the
/// message huge.
fn shown(text: &[u8]) -> String {
    const MAX: usize = 40;
    let cut = &text[..text.len().min(MAX)];
    let mut quoted = format!("\"{}\"", String::from_utf8_lossy(cut).escape_debug());
    if text.len() > MAX {
        quoted.push_str("...");
    }
    quoted
}

fn parse_header(bytes: &[u8]) -> Result<Header, String> {
    let mut format = None;
    let mut elements: Vec<Element> = Vec::new();
    // Element names seen so far (a set, so a header of many elements stays linear).
    let mut element_names = std::collections::HashSet::new();
    let mut pos = 0;
    let mut line_no = 0;
    loop {
        if pos >= bytes.len() {
            return Err(if line_no == 0 {
                "empty file; expected a PLY header".to_string()
            } else {
                format!("line {line_no}: the header ends without an \"end_header\" line")
            });
        }
        let end = bytes[pos..]
            .iter()
            .position(|&b| b == b'\n')
            .map_or(bytes.len(), |i| pos + i);
        let raw = &bytes[pos..end];
        let raw = raw.strip_suffix(b"\r").unwrap_or(raw);
        pos = (end + 1).min(bytes.len());
        line_no += 1;

        if line_no == 1 {
            if raw.trim_ascii_end() != b"ply" {
                return Err(format!(
                    "line 1: not a PLY file (the first line is {}, expected \"ply\")",
                    shown(raw)
                ));
            }
            continue;
        }
        let line = std::str::from_utf8(raw)
            .map_err(|_| format!("line {line_no}: header line is not text: {}", shown(raw)))?;
        let words: Vec<&str> = line.split_ascii_whitespace().collect();
        let Some(&keyword) = words.first() else {
            continue;
        };
        let bad = |what: &str| format!("line {line_no}: {what}: {}", shown(raw));
        match keyword {
            "comment" | "obj_info" => {}
            "format" => {
                if format.is_some() {
                    return Err(bad("second \"format\" line"));
                }
                let [_, name, _version] = words[..] else {
                    return Err(bad(
                        "expected \"format <ascii|binary_little_endian|binary_big_endian> 1.0\"",
                    ));
                };
                format = Some(match name {
                    "ascii" => Format::Ascii,
                    "binary_little_endian" => Format::BinaryLittleEndian,
                    "binary_big_endian" => Format::BinaryBigEndian,
                    _ => return Err(bad("unknown format")),
                });
            }
            "element" => {
                let [_, name, count] = words[..] else {
                    return Err(bad("expected \"element <name> <count>\""));
                };
                let count = if count.starts_with('-') {
                    return Err(bad("negative element count"));
                } else {
                    count
                        .parse::<u64>()
                        .map_err(|_| bad("element count is not a whole number"))?
                };
                if !element_names.insert(name) {
                    return Err(bad("element declared twice"));
                }
                elements.push(Element {
                    name: name.to_string(),
                    count,
                    properties: Vec::new(),
                });
            }
            "property" => {
                let Some(element) = elements.last_mut() else {
                    return Err(bad("property before any element"));
                };
                let scalar = |name: &str| {
                    ScalarType::from_name(name)
                        .ok_or_else(|| bad(&format!("unknown property type \"{name}\"")))
                };
                let (kind, name) = match words[..] {
                    [_, "list", count, item, name] => {
                        let count = scalar(count)?;
                        if !count.is_integer() {
                            return Err(bad("list count type must be an integer type"));
                        }
                        let item = scalar(item)?;
                        (PropertyKind::List { count, item }, name)
                    }
                    [_, "list", ..] => {
                        return Err(bad(
                            "expected \"property list <count type> <item type> <name>\"",
                        ))
                    }
                    [_, ty, name] => (PropertyKind::Scalar(scalar(ty)?), name),
                    _ => return Err(bad("expected \"property <type> <name>\"")),
                };
                element.properties.push(Property {
                    name: name.to_string(),
                    kind,
                });
            }
            "end_header" => {
                let format = format
                    .ok_or_else(|| format!("line {line_no}: header has no \"format\" line"))?;
                return Ok(Header {
                    format,
                    elements,
                    body_offset: pos,
                    body_len: bytes.len() - pos,
                    body_line: line_no + 1,
                });
            }
            _ => return Err(bad("unknown header keyword")),
        }
    }
}

/// Reads the values of a PLY body, ASCII or binary.
trait BodyReader {
    /// Where the next value starts.
    fn location(&mut self) -> Location;
    /// Reads one value of type `ty`, converted to `f64` as rply does.
    fn read_value(&mut self, ty: ScalarType) -> Result<f64, String>;
    /// Reads one value of type `ty` that must be a whole number (a list count or an index).
    fn read_integer(&mut self, ty: ScalarType) -> Result<i64, String>;
    /// Reads past `n` values of type `ty`.
    fn skip_values(&mut self, ty: ScalarType, n: u64) -> Result<(), String>;

    /// Reads past every instance of `element`.
    fn skip_element(&mut self, element: &Element) -> Result<(), String> {
        skip_element_values(self, element)
    }
}

/// Reads past every instance of `element` value by value.
fn skip_element_values<R: BodyReader + ?Sized>(
    reader: &mut R,
    element: &Element,
) -> Result<(), String> {
    // An element without properties takes no bytes, whatever its claimed count.
    if element.properties.is_empty() {
        return Ok(());
    }
    for i in 0..element.count {
        for property in &element.properties {
            match property.kind {
                PropertyKind::Scalar(ty) => reader.skip_values(ty, 1)?,
                PropertyKind::List { count, item } => {
                    let n = read_list_count(reader, count, element, i, property)?;
                    reader.skip_values(item, n)?;
                }
            }
        }
    }
    Ok(())
}

fn read_list_count<R: BodyReader + ?Sized>(
    reader: &mut R,
    ty: ScalarType,
    element: &Element,
    instance: u64,
    property: &Property,
) -> Result<u64, String> {
    let at = reader.location();
    let n = reader.read_integer(ty)?;
    u64::try_from(n).map_err(|_| {
        format!(
            "{at}: {} {instance}: negative list count {n} for property \"{}\"",
            element.name, property.name
        )
    })
}

/// Converts a float read where a whole number is needed (rply allows float index lists).
fn float_to_integer(value: f64, at: Location, ty: ScalarType) -> Result<i64, String> {
    if value.fract() == 0.0 && value.abs() < 9.0e15 {
        Ok(value as i64)
    } else {
        Err(format!(
            "{at}: expected a whole number in {} value, found {value}",
            ty.with_article()
        ))
    }
}

struct BinaryReader<'a, const BIG_ENDIAN: bool> {
    bytes: &'a [u8],
    pos: usize,
}

macro_rules! read_binary {
    ($reader:expr, $ty:ty, $scalar:expr) => {{
        let bytes = $reader.take::<{ std::mem::size_of::<$ty>() }>($scalar)?;
        if BIG_ENDIAN {
            <$ty>::from_be_bytes(bytes)
        } else {
            <$ty>::from_le_bytes(bytes)
        }
    }};
}

impl<const BIG_ENDIAN: bool> BinaryReader<'_, BIG_ENDIAN> {
    #[inline(always)]
    fn take<const N: usize>(&mut self, ty: ScalarType) -> Result<[u8; N], String> {
        match self
            .bytes
            .get(self.pos..)
            .and_then(|rest| rest.first_chunk::<N>())
        {
            Some(chunk) => {
                self.pos += N;
                Ok(*chunk)
            }
            None => Err(self.end_of_file(ty)),
        }
    }

    #[cold]
    fn end_of_file(&self, ty: ScalarType) -> String {
        format!(
            "byte offset {}: unexpected end of file reading {} value",
            self.pos,
            ty.with_article()
        )
    }

    #[inline]
    fn advance(&mut self, n: u64, what: impl FnOnce() -> String) -> Result<(), String> {
        let remaining = (self.bytes.len() - self.pos) as u64;
        if n > remaining {
            return Err(format!(
                "byte offset {}: unexpected end of file: {} need {n} bytes, {remaining} remain",
                self.pos,
                what()
            ));
        }
        self.pos += n as usize;
        Ok(())
    }
}

impl<const BIG_ENDIAN: bool> BodyReader for BinaryReader<'_, BIG_ENDIAN> {
    fn location(&mut self) -> Location {
        Location::Byte(self.pos)
    }

    #[inline]
    fn read_value(&mut self, ty: ScalarType) -> Result<f64, String> {
        Ok(match ty {
            ScalarType::I8 => f64::from(read_binary!(self, i8, ty)),
            ScalarType::U8 => f64::from(read_binary!(self, u8, ty)),
            ScalarType::I16 => f64::from(read_binary!(self, i16, ty)),
            ScalarType::U16 => f64::from(read_binary!(self, u16, ty)),
            ScalarType::I32 => f64::from(read_binary!(self, i32, ty)),
            ScalarType::U32 => f64::from(read_binary!(self, u32, ty)),
            ScalarType::F32 => f64::from(read_binary!(self, f32, ty)),
            ScalarType::F64 => read_binary!(self, f64, ty),
        })
    }

    #[inline]
    fn read_integer(&mut self, ty: ScalarType) -> Result<i64, String> {
        Ok(match ty {
            ScalarType::I8 => i64::from(read_binary!(self, i8, ty)),
            ScalarType::U8 => i64::from(read_binary!(self, u8, ty)),
            ScalarType::I16 => i64::from(read_binary!(self, i16, ty)),
            ScalarType::U16 => i64::from(read_binary!(self, u16, ty)),
            ScalarType::I32 => i64::from(read_binary!(self, i32, ty)),
            ScalarType::U32 => i64::from(read_binary!(self, u32, ty)),
            ScalarType::F32 | ScalarType::F64 => {
                let at = self.location();
                let value = self.read_value(ty)?;
                float_to_integer(value, at, ty)?
            }
        })
    }

    #[inline]
    fn skip_values(&mut self, ty: ScalarType, n: u64) -> Result<(), String> {
        let bytes = n.saturating_mul(ty.size() as u64);
        self.advance(bytes, || format!("{n} {} values", ty.name()))
    }

    fn skip_element(&mut self, element: &Element) -> Result<(), String> {
        if !element.is_all_scalar() {
            return skip_element_values(self, element);
        }
        // Fixed-size instances: skip them all at once.
        let size = element.min_instance_bytes(Format::BinaryLittleEndian);
        let bytes = element.count.saturating_mul(size);
        self.advance(bytes, || {
            format!("{} \"{}\" elements", element.count, element.name)
        })
    }
}

struct AsciiReader<'a> {
    bytes: &'a [u8],
    pos: usize,
    line: usize,
}

impl<'a> AsciiReader<'a> {
    fn skip_whitespace(&mut self) {
        while let Some(&b) = self.bytes.get(self.pos) {
            match b {
                b'\n' => self.line += 1,
                b' ' | b'\t' | b'\r' | 0x0b | 0x0c => {}
                _ => break,
            }
            self.pos += 1;
        }
    }

    #[inline]
    fn next_token(&mut self, ty: ScalarType) -> Result<&'a [u8], String> {
        self.skip_whitespace();
        if self.pos >= self.bytes.len() {
            return Err(format!(
                "line {}: unexpected end of file reading {} value",
                self.line,
                ty.with_article()
            ));
        }
        let start = self.pos;
        while let Some(&b) = self.bytes.get(self.pos) {
            if b.is_ascii_whitespace() || b == 0x0b {
                break;
            }
            self.pos += 1;
        }
        Ok(&self.bytes[start..self.pos])
    }
}

/// Parses a decimal integer with an optional sign, without allocating.
fn parse_integer(token: &[u8]) -> Option<i64> {
    let (negative, digits) = match token.split_first() {
        Some((b'-', rest)) => (true, rest),
        Some((b'+', rest)) => (false, rest),
        _ => (false, token),
    };
    if digits.is_empty() {
        return None;
    }
    let mut value: i64 = 0;
    for &digit in digits {
        if !digit.is_ascii_digit() {
            return None;
        }
        value = value
            .checked_mul(10)?
            .checked_add(i64::from(digit - b'0'))?;
    }
    Some(if negative { -value } else { value })
}

/// Parses a decimal number (as `strtod` would), without allocating.
fn parse_float(token: &[u8]) -> Option<f64> {
    std::str::from_utf8(token).ok()?.parse::<f64>().ok()
}

impl BodyReader for AsciiReader<'_> {
    fn location(&mut self) -> Location {
        self.skip_whitespace();
        Location::Line(self.line)
    }

    fn read_value(&mut self, ty: ScalarType) -> Result<f64, String> {
        if ty.is_integer() {
            Ok(self.read_integer(ty)? as f64)
        } else {
            let token = self.next_token(ty)?;
            parse_float(token).ok_or_else(|| {
                format!(
                    "line {}: expected a number for {} value, found {}",
                    self.line,
                    ty.with_article(),
                    shown(token)
                )
            })
        }
    }

    fn read_integer(&mut self, ty: ScalarType) -> Result<i64, String> {
        let token = self.next_token(ty)?;
        let at = Location::Line(self.line);
        if ty.is_integer() {
            parse_integer(token).ok_or_else(|| {
                format!(
                    "{at}: expected a whole number for {} value, found {}",
                    ty.with_article(),
                    shown(token)
                )
            })
        } else {
            let value = parse_float(token).ok_or_else(|| {
                format!(
                    "{at}: expected a number for {} value, found {}",
                    ty.with_article(),
                    shown(token)
                )
            })?;
            float_to_integer(value, at, ty)
        }
    }

    fn skip_values(&mut self, ty: ScalarType, n: u64) -> Result<(), String> {
        for _ in 0..n {
            self.next_token(ty)?;
        }
        Ok(())
    }
}

/// Where each vertex property goes: an index into the per-vertex scratch array
/// `[x, y, z, nx, ny, nz, u, v]`, or nowhere.
type VertexSlots = Vec<Option<usize>>;

const UV_NAMES: [(&str, &str); 4] = [
    ("u", "v"),
    ("s", "t"),
    ("texture_u", "texture_v"),
    ("texture_s", "texture_t"),
];

/// Decides which vertex properties pbrt-v3 would use; returns the slots and whether normals
/// and uvs are present.
fn vertex_slots(vertex: &Element) -> Result<(VertexSlots, bool, bool), String> {
    let mut slots: VertexSlots = vec![None; vertex.properties.len()];
    let mut assign = |names: &[&str], first_slot: usize| -> Result<bool, String> {
        let Some(found) = names
            .iter()
            .map(|name| vertex.property(name))
            .collect::<Option<Vec<usize>>>()
        else {
            return Ok(false);
        };
        for (k, &index) in found.iter().enumerate() {
            let property = &vertex.properties[index];
            if let PropertyKind::List { .. } = property.kind {
                return Err(format!(
                    "vertex property \"{}\" is a list; expected a single value",
                    property.name
                ));
            }
            slots[index] = Some(first_slot + k);
        }
        Ok(true)
    };
    if !assign(&["x", "y", "z"], 0)? {
        return Err("vertex element lacks one of the properties x, y, z".to_string());
    }
    let has_normals = assign(&["nx", "ny", "nz"], 3)?;
    let mut has_uvs = false;
    for (u, v) in UV_NAMES {
        if assign(&[u, v], 6)? {
            has_uvs = true;
            break;
        }
    }
    Ok((slots, has_normals, has_uvs))
}

/// The face property holding vertex indices.
fn face_index_property(face: &Element) -> Result<usize, String> {
    let index = face
        .property("vertex_indices")
        .or_else(|| face.property("vertex_index"))
        .ok_or("face element has no \"vertex_indices\" property")?;
    match face.properties[index].kind {
        PropertyKind::List { .. } => Ok(index),
        PropertyKind::Scalar(_) => Err(format!(
            "face property \"{}\" is a single value; expected a list",
            face.properties[index].name
        )),
    }
}

/// Checks that the body can hold what the header claims before anything is allocated.
fn check_claimed_sizes(header: &Header, body_len: usize) -> Result<(), String> {
    // The last ASCII value needs no separator after it.
    let slack = u128::from(header.format == Format::Ascii);
    let available = body_len as u128 + slack;
    let mut needed: u128 = 0;
    for element in &header.elements {
        let element_needed =
            u128::from(element.count) * u128::from(element.min_instance_bytes(header.format));
        needed += element_needed;
        if needed > available {
            return Err(format!(
                "element \"{}\" claims {} instances, which with the elements before it need at \
                 least {needed} bytes, but only {body_len} bytes follow the header \
                 (truncated file or bad count)",
                element.name, element.count
            ));
        }
    }
    Ok(())
}

fn parse(bytes: &[u8]) -> Result<MeshData, String> {
    let header = parse_header(bytes)?;
    let find = |name: &str| header.elements.iter().position(|e| e.name == name);
    let (Some(vertex_index), Some(face_index)) = (find("vertex"), find("face")) else {
        return Err("no \"vertex\" and \"face\" elements found".to_string());
    };
    let (vertex, face) = (&header.elements[vertex_index], &header.elements[face_index]);
    if vertex.count == 0 || face.count == 0 {
        return Err(format!(
            "the mesh is empty ({} vertices, {} faces)",
            vertex.count, face.count
        ));
    }
    if vertex.count > u64::from(u32::MAX) {
        return Err(format!(
            "{} vertices are more than 32-bit indices can address",
            vertex.count
        ));
    }
    let plan = Plan::new(&header, vertex_index, face_index)?;
    check_claimed_sizes(&header, header.body_len)?;

    match header.format {
        Format::Ascii => plan.read(&mut AsciiReader {
            bytes,
            pos: header.body_offset,
            line: header.body_line,
        }),
        Format::BinaryLittleEndian => plan.read(&mut BinaryReader::<false> {
            bytes,
            pos: header.body_offset,
        }),
        Format::BinaryBigEndian => plan.read(&mut BinaryReader::<true> {
            bytes,
            pos: header.body_offset,
        }),
    }
}

/// What to do with each element and property of a validated header.
struct Plan<'h> {
    header: &'h Header,
    vertex_index: usize,
    face_index: usize,
    vertex_slots: VertexSlots,
    has_normals: bool,
    has_uvs: bool,
    face_list: usize,
}

impl<'h> Plan<'h> {
    fn new(header: &'h Header, vertex_index: usize, face_index: usize) -> Result<Self, String> {
        let (vertex_slots, has_normals, has_uvs) = vertex_slots(&header.elements[vertex_index])?;
        let face_list = face_index_property(&header.elements[face_index])?;
        Ok(Self {
            header,
            vertex_index,
            face_index,
            vertex_slots,
            has_normals,
            has_uvs,
            face_list,
        })
    }

    fn read<R: BodyReader>(&self, reader: &mut R) -> Result<MeshData, String> {
        let mut mesh = MeshData::default();
        let mut skipped_faces = 0u64;
        for (index, element) in self.header.elements.iter().enumerate() {
            if index == self.vertex_index {
                self.read_vertices(reader, element, &mut mesh)?;
            } else if index == self.face_index {
                skipped_faces = self.read_faces(reader, element, &mut mesh)?;
            } else {
                reader.skip_element(element)?;
            }
        }
        if skipped_faces > 0 {
            mesh.warnings.push(format!(
                "ignored {skipped_faces} faces with other than 3 or 4 vertices (only triangles \
                 and quads are supported)"
            ));
        }
        Ok(mesh)
    }

    fn read_vertices<R: BodyReader>(
        &self,
        reader: &mut R,
        vertex: &Element,
        mesh: &mut MeshData,
    ) -> Result<(), String> {
        // check_claimed_sizes bounded vertex.count by the file size.
        let count = vertex.count as usize;
        let mut positions = Vec::with_capacity(count);
        let mut normals = Vec::with_capacity(if self.has_normals { count } else { 0 });
        let mut uvs = Vec::with_capacity(if self.has_uvs { count } else { 0 });
        for i in 0..vertex.count {
            let at = reader.location();
            let mut values = [0.0f32; 8];
            for (property, slot) in vertex.properties.iter().zip(&self.vertex_slots) {
                match (property.kind, slot) {
                    (PropertyKind::Scalar(ty), Some(slot)) => {
                        values[*slot] = reader.read_value(ty)? as f32;
                    }
                    (PropertyKind::Scalar(ty), None) => reader.skip_values(ty, 1)?,
                    (PropertyKind::List { count, item }, _) => {
                        let n = read_list_count(reader, count, vertex, i, property)?;
                        reader.skip_values(item, n)?;
                    }
                }
            }
            let position = Vec3::new(values[0], values[1], values[2]);
            if !position.is_finite() {
                return Err(format!(
                    "{at}: vertex {i} has a non-finite position {position}"
                ));
            }
            positions.push(position);
            if self.has_normals {
                let normal = Vec3::new(values[3], values[4], values[5]);
                if !normal.is_finite() {
                    return Err(format!("{at}: vertex {i} has a non-finite normal {normal}"));
                }
                normals.push(normal);
            }
            if self.has_uvs {
                let uv = Vec2::new(values[6], values[7]);
                if !uv.is_finite() {
                    return Err(format!(
                        "{at}: vertex {i} has non-finite texture coordinates {uv}"
                    ));
                }
                uvs.push(uv);
            }
        }
        mesh.positions = positions;
        mesh.normals = self.has_normals.then_some(normals);
        mesh.uvs = self.has_uvs.then_some(uvs);
        Ok(())
    }

    /// Reads the faces into `mesh.indices`; returns how many were skipped for their size.
    fn read_faces<R: BodyReader>(
        &self,
        reader: &mut R,
        face: &Element,
        mesh: &mut MeshData,
    ) -> Result<u64, String> {
        let vertex_count = self.header.elements[self.vertex_index].count;
        mesh.indices
            .reserve(self.triangle_capacity_hint(face).saturating_mul(3));
        let mut skipped = 0u64;
        for f in 0..face.count {
            for (p, property) in face.properties.iter().enumerate() {
                match property.kind {
                    PropertyKind::Scalar(ty) => reader.skip_values(ty, 1)?,
                    PropertyKind::List { count, item } => {
                        let n = read_list_count(reader, count, face, f, property)?;
                        if p != self.face_list || !(n == 3 || n == 4) {
                            if p == self.face_list {
                                skipped += 1;
                            }
                            reader.skip_values(item, n)?;
                            continue;
                        }
                        let mut corners = [0u32; 4];
                        for corner in corners.iter_mut().take(n as usize) {
                            let at = reader.location();
                            let index = reader.read_integer(item)?;
                            *corner = u32::try_from(index)
                                .ok()
                                .filter(|&i| u64::from(i) < vertex_count)
                                .ok_or_else(|| {
                                    format!(
                                        "{at}: face {f}: vertex index {index} is out of range \
                                         [0, {vertex_count})"
                                    )
                                })?;
                        }
                        // A quad (0 1 2 3) is split into (0 1 2) and (3 0 2), as pbrt-v3 does.
                        mesh.indices.extend_from_slice(&corners[..3]);
                        if n == 4 {
                            mesh.indices
                                .extend_from_slice(&[corners[3], corners[0], corners[2]]);
                        }
                    }
                }
            }
        }
        Ok(skipped)
    }

    /// How many triangles to reserve room for: the face count, but never more than the body
    /// could hold if every face were a triangle.
    fn triangle_capacity_hint(&self, face: &Element) -> usize {
        let item_size = match face.properties[self.face_list].kind {
            PropertyKind::List { item, .. } => item.size() as u64,
            PropertyKind::Scalar(_) => 1,
        };
        let per_triangle = match self.header.format {
            Format::Ascii => face.min_instance_bytes(Format::Ascii) + 6,
            _ => face.min_instance_bytes(self.header.format) + 3 * item_size,
        };
        let body_len = self.header.body_len as u64;
        usize::try_from(face.count.min(body_len / per_triangle.max(1))).unwrap_or(0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parse_integer_handles_signs_and_overflow() {
        assert_eq!(parse_integer(b"0"), Some(0));
        assert_eq!(parse_integer(b"+42"), Some(42));
        assert_eq!(parse_integer(b"-7"), Some(-7));
        assert_eq!(parse_integer(b"9223372036854775807"), Some(i64::MAX));
        assert_eq!(parse_integer(b"9223372036854775808"), None);
        for bad in [&b""[..], b"-", b"+", b"1.0", b"1e3", b"12a", b"--1"] {
            assert_eq!(parse_integer(bad), None, "{bad:?}");
        }
    }

    #[test]
    fn shown_quotes_and_shortens() {
        assert_eq!(shown(b"abc"), "\"abc\"");
        assert_eq!(shown(b"a\"b\n"), "\"a\\\"b\\n\"");
        let long = shown(&[b'x'; 100]);
        assert!(long.ends_with("\"...") && long.len() == 45, "{long}");
    }

    #[test]
    fn articles_in_type_names() {
        assert_eq!(ScalarType::I32.with_article(), "an int");
        assert_eq!(ScalarType::U8.with_article(), "a uchar");
        assert_eq!(ScalarType::F64.with_article(), "a double");
    }
}
