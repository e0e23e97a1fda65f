//! The directive parser: reads tokens, expands `Include`/`Import`, tracks
//! the options/world block state and calls the [`ParserTarget`].
//!
//! `Shape "sphere" "float radius" [ 1 ]` becomes
//! `target.shape("sphere", params, loc)`. Syntax errors stop parsing;
//! recoverable problems (unknown parameter types, directives in the wrong
//! block, unmatched `AttributeEnd`) go to [`ParserTarget::warning`].

use std::path::{Path, PathBuf};
use std::sync::Arc;

use crate::diag::{Diagnostic, Loc, SourceFile};
use crate::lexer::{self, LexError, Lexer, TokKind, Token};
use crate::params::{Param, ParamSet, ParamType, ParamValue, SpectrumFile};
use crate::source::{self, Window};
use crate::target::{ActiveTransform, ParserTarget};

/// Deepest allowed `Include` nesting.
pub(crate) const MAX_INCLUDE_DEPTH: usize = 32;

struct Frame {
    lx: Lexer,
    /// Where this file was included from (`None` for the top file).
    included_from: Option<Loc>,
    /// Canonical path, for cycle detection.
    canonical: Option<PathBuf>,
}

/// Which block a directive belongs in.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Block {
    Options,
    World,
    Any,
}

/// Values collected for one parameter before its type is checked.
enum Values {
    Empty,
    Ints(Vec<i32>),
    Floats(Vec<f32>),
    Strings(Vec<String>),
}

pub(crate) struct Parser<'t> {
    target: &'t mut dyn ParserTarget,
    /// Window size for reading included files.
    window: usize,
    stack: Vec<Frame>,
    in_world: bool,
    /// Open AttributeBegin (or ObjectBegin) locations.
    attrs: Vec<Loc>,
    /// Open transform pushes; AttributeBegin pushes here too, as in pbrt-v3.
    xforms: Vec<Loc>,
    object: Option<Loc>,
    eof: Option<Loc>,
}

type PResult<T> = Result<T, Diagnostic>;

impl<'t> Parser<'t> {
    /// A parser reading `lx` (the top file) with `window`-byte windows for included files.
    pub fn new(
        lx: Lexer,
        canonical: Option<PathBuf>,
        window: usize,
        target: &'t mut dyn ParserTarget,
    ) -> Self {
        Parser {
            target,
            window,
            stack: vec![Frame {
                lx,
                included_from: None,
                canonical,
            }],
            in_world: false,
            attrs: Vec::new(),
            xforms: Vec::new(),
            object: None,
            eof: None,
        }
    }

    fn lx(&mut self) -> &mut Lexer {
        &mut self
            .stack
            .last_mut()
            .expect("include stack is non-empty while parsing")
            .lx
    }

    /// A diagnostic at `off` in the current file, with the include chain.
    fn diag_at(&mut self, off: usize, error: bool, msg: impl Into<String>) -> Diagnostic {
        let loc = self.lx().loc(off);
        self.diag(&loc, error, msg)
    }

    fn diag(&self, loc: &Loc, error: bool, msg: impl Into<String>) -> Diagnostic {
        let mut d = if error {
            Diagnostic::error(loc, msg)
        } else {
            Diagnostic::warning(loc, msg)
        };
        for f in self.stack.iter().rev() {
            if let Some(from) = &f.included_from {
                d = d.with_note(from, "included from");
            }
        }
        d
    }

    fn lex_err(&mut self, (off, msg): LexError) -> Diagnostic {
        self.diag_at(off, true, msg)
    }

    fn warn(&mut self, loc: &Loc, msg: impl Into<String>) {
        let d = self.diag(loc, false, msg);
        self.target.warning(d);
    }

    fn next(&mut self) -> PResult<Option<Token>> {
        let r = self.lx().next_token();
        r.map_err(|e| self.lex_err(e))
    }

    /// The next token, which must exist: `what` says what was expected.
    fn expect(&mut self, what: &str) -> PResult<Token> {
        match self.next()? {
            Some(t) => Ok(t),
            None => {
                let off = self.lx().eof_offset();
                Err(self.diag_at(off, true, format!("premature end of file: expected {what}")))
            }
        }
    }

    fn describe(&self, t: &Token) -> String {
        let lx = &self.stack.last().expect("include stack is non-empty").lx;
        match t.kind {
            TokKind::Str { .. } => format!("string \"{}\"", lexer::shorten(lx.text(t))),
            _ => format!("\"{}\"", lexer::shorten(lx.text(t))),
        }
    }

    fn number(&mut self, directive: &str) -> PResult<f32> {
        let t = self.expect(&format!("a number for {directive}"))?;
        if t.kind == TokKind::Word {
            if let Some(v) = lexer::parse_f32(self.lx().text(&t)) {
                return Ok(v);
            }
            let msg = lexer::number_error(self.lx().text(&t));
            return Err(self.diag_at(t.at, true, msg));
        }
        let msg = format!(
            "expected a number for {directive}, found {}",
            self.describe(&t)
        );
        Err(self.diag_at(t.at, true, msg))
    }

    fn numbers<const N: usize>(&mut self, directive: &str) -> PResult<[f32; N]> {
        let mut v = [0.0; N];
        for x in &mut v {
            *x = self.number(directive)?;
        }
        Ok(v)
    }

    /// `[ 16 numbers ]` for Transform and ConcatTransform.
    fn matrix(&mut self, directive: &str) -> PResult<[f32; 16]> {
        let open = self.expect(&format!("'[' after {directive}"))?;
        if open.kind != TokKind::LBracket {
            let msg = format!(
                "expected '[' after {directive}, found {}",
                self.describe(&open)
            );
            return Err(self.diag_at(open.at, true, msg));
        }
        let m = self.numbers::<16>(directive)?;
        let close = self.expect(&format!("']' closing {directive}"))?;
        if close.kind != TokKind::RBracket {
            let msg = format!(
                "{directive} takes 16 numbers; expected ']', found {}",
                self.describe(&close)
            );
            return Err(self.diag_at(close.at, true, msg));
        }
        Ok(m)
    }

    /// A quoted string argument.
    fn string(&mut self, what: &str) -> PResult<String> {
        let t = self.expect(what)?;
        if let TokKind::Str { .. } = t.kind {
            return Ok(self.lx().string_value(&t).into_owned());
        }
        let msg = format!("expected {what}, found {}", self.describe(&t));
        Err(self.diag_at(t.at, true, msg))
    }

    /// Parses all of the input.
    pub fn run(mut self) -> PResult<()> {
        while !self.stack.is_empty() {
            let Some(tok) = self.next()? else {
                if self.stack.len() == 1 {
                    let off = self.lx().eof_offset();
                    self.eof = Some(self.lx().loc(off));
                }
                self.stack.pop();
                continue;
            };
            if tok.kind != TokKind::Word {
                let msg = format!("expected a directive, found {}", self.describe(&tok));
                return Err(self.diag_at(tok.at, true, msg));
            }
            let name = self.lx().text(&tok).to_string();
            let loc = self.lx().loc(tok.at);
            self.directive(&name, &tok, &loc)?;
        }
        let eof = self.eof.take().unwrap_or_else(Loc::unknown);
        self.close_blocks(&eof);
        Ok(())
    }

    /// pbrt-v3's block checks: false (with a warning) if `name` is not
    /// allowed here.
    fn allowed(&mut self, name: &str, block: Block, loc: &Loc) -> bool {
        let msg = match block {
            Block::Options if self.in_world => {
                format!(
                    "Options cannot be set inside world block; \"{name}\" not allowed.  Ignoring."
                )
            }
            Block::World if !self.in_world => {
                format!("Scene description must be inside world block; \"{name}\" not allowed. Ignoring.")
            }
            _ => return true,
        };
        self.warn(loc, msg);
        false
    }

    /// Warns about blocks left open at WorldEnd or end of input.
    fn close_blocks(&mut self, at: &Loc) {
        while let Some(open) = self.attrs.pop() {
            self.xforms.pop();
            let d = self
                .diag(at, false, "Missing end to AttributeBegin")
                .with_note(&open, "AttributeBegin at");
            self.target.warning(d);
        }
        while let Some(open) = self.xforms.pop() {
            let d = self
                .diag(at, false, "Missing end to TransformBegin")
                .with_note(&open, "TransformBegin at");
            self.target.warning(d);
        }
        self.object = None;
    }

    fn directive(&mut self, name: &str, tok: &Token, loc: &Loc) -> PResult<()> {
        use Block::{Any, Options, World};
        match name {
            "Identity" => self.target.identity(loc),
            "Translate" => {
                let v = self.numbers(name)?;
                self.target.translate(v, loc);
            }
            "Scale" => {
                let v = self.numbers(name)?;
                self.target.scale(v, loc);
            }
            "Rotate" => {
                let [a, x, y, z] = self.numbers(name)?;
                self.target.rotate(a, [x, y, z], loc);
            }
            "LookAt" => {
                let [ex, ey, ez, lx, ly, lz, ux, uy, uz] = self.numbers(name)?;
                self.target
                    .look_at([ex, ey, ez], [lx, ly, lz], [ux, uy, uz], loc);
            }
            "Transform" => {
                let m = self.matrix(name)?;
                self.target.transform(m, loc);
            }
            "ConcatTransform" => {
                let m = self.matrix(name)?;
                self.target.concat_transform(m, loc);
            }
            "CoordinateSystem" => {
                let n = self.string("a coordinate system name")?;
                self.target.coordinate_system(&n, loc);
            }
            "CoordSysTransform" => {
                let n = self.string("a coordinate system name")?;
                self.target.coord_sys_transform(&n, loc);
            }
            "ActiveTransform" => {
                let t = self.expect("All, StartTime or EndTime")?;
                let which = match (t.kind, self.lx().text(&t)) {
                    (TokKind::Word, "All") => ActiveTransform::All,
                    (TokKind::Word, "StartTime") => ActiveTransform::StartTime,
                    (TokKind::Word, "EndTime") => ActiveTransform::EndTime,
                    _ => {
                        let msg = format!(
                            "ActiveTransform takes All, StartTime or EndTime, found {}",
                            self.describe(&t)
                        );
                        return Err(self.diag_at(t.at, true, msg));
                    }
                };
                self.target.active_transform(which, loc);
            }
            "TransformTimes" => {
                let [s, e] = self.numbers(name)?;
                if self.allowed(name, Options, loc) {
                    self.target.transform_times(s, e, loc);
                }
            }
            "ReverseOrientation" => {
                if self.allowed(name, World, loc) {
                    self.target.reverse_orientation(loc);
                }
            }
            "Camera" | "Sampler" | "Film" | "PixelFilter" | "Integrator" | "Accelerator"
            | "MakeNamedMedium" | "Shape" | "Material" | "MakeNamedMaterial" | "LightSource"
            | "AreaLightSource" => {
                let kind = self.string(&format!("a quoted type name after {name}"))?;
                let params = self.params()?;
                let block = match name {
                    "MakeNamedMedium" => Any,
                    "Camera" | "Sampler" | "Film" | "PixelFilter" | "Integrator"
                    | "Accelerator" => Options,
                    _ => World,
                };
                if !self.allowed(name, block, loc) {
                    return Ok(());
                }
                let t = &mut *self.target;
                match name {
                    "Camera" => t.camera(&kind, params, loc),
                    "Sampler" => t.sampler(&kind, params, loc),
                    "Film" => t.film(&kind, params, loc),
                    "PixelFilter" => t.pixel_filter(&kind, params, loc),
                    "Integrator" => t.integrator(&kind, params, loc),
                    "Accelerator" => t.accelerator(&kind, params, loc),
                    "MakeNamedMedium" => t.make_named_medium(&kind, params, loc),
                    "Shape" => t.shape(&kind, params, loc),
                    "Material" => t.material(&kind, params, loc),
                    "MakeNamedMaterial" => t.make_named_material(&kind, params, loc),
                    "LightSource" => t.light_source(&kind, params, loc),
                    _ => t.area_light_source(&kind, params, loc),
                }
            }
            "Texture" => {
                let tex = self.string("a quoted texture name")?;
                let ty = self.string("a quoted texture type (\"float\" or \"spectrum\")")?;
                let class = self.string("a quoted texture class")?;
                let params = self.params()?;
                if self.allowed(name, World, loc) {
                    self.target.texture(&tex, &ty, &class, params, loc);
                }
            }
            "MediumInterface" => {
                let inside = self.string("a quoted medium name")?;
                // The second name is optional.
                let outside = match self.next()? {
                    Some(
                        t @ Token {
                            kind: TokKind::Str { .. },
                            ..
                        },
                    ) => self.lx().string_value(&t).into_owned(),
                    Some(t) => {
                        self.lx().unread(t);
                        inside.clone()
                    }
                    None => inside.clone(),
                };
                self.target.medium_interface(&inside, &outside, loc);
            }
            "NamedMaterial" => {
                let n = self.string("a quoted material name")?;
                if self.allowed(name, World, loc) {
                    self.target.named_material(&n, loc);
                }
            }
            "WorldBegin" => {
                if self.allowed(name, Options, loc) {
                    self.in_world = true;
                    self.target.world_begin(loc);
                }
            }
            "WorldEnd" => {
                if self.allowed(name, World, loc) {
                    self.close_blocks(loc);
                    self.in_world = false;
                    self.target.world_end(loc);
                }
            }
            "AttributeBegin" | "TransformBegin" => {
                if self.allowed(name, World, loc) {
                    self.xforms.push(loc.clone());
                    if name == "AttributeBegin" {
                        self.attrs.push(loc.clone());
                        self.target.attribute_begin(loc);
                    } else {
                        self.target.transform_begin(loc);
                    }
                }
            }
            "AttributeEnd" => {
                if self.allowed(name, World, loc) {
                    if self.attrs.pop().is_none() {
                        self.warn(loc, "Unmatched AttributeEnd encountered. Ignoring it.");
                    } else {
                        self.xforms.pop();
                        self.target.attribute_end(loc);
                    }
                }
            }
            "TransformEnd" => {
                if self.allowed(name, World, loc) {
                    if self.xforms.pop().is_none() {
                        self.warn(loc, "Unmatched TransformEnd encountered. Ignoring it.");
                    } else {
                        self.target.transform_end(loc);
                    }
                }
            }
            "ObjectBegin" => {
                let n = self.string("a quoted object name")?;
                if self.allowed(name, World, loc) {
                    if let Some(open) = self.object.take() {
                        let d = self
                            .diag(
                                loc,
                                false,
                                "ObjectBegin called inside of instance definition",
                            )
                            .with_note(&open, "ObjectBegin at");
                        self.target.warning(d);
                    }
                    // pbrt-v3's ObjectBegin implies an AttributeBegin.
                    self.object = Some(loc.clone());
                    self.attrs.push(loc.clone());
                    self.xforms.push(loc.clone());
                    self.target.object_begin(&n, loc);
                }
            }
            "ObjectEnd" => {
                if self.allowed(name, World, loc) {
                    if self.object.take().is_none() {
                        self.warn(
                            loc,
                            "ObjectEnd called outside of instance definition. Ignoring it.",
                        );
                    } else {
                        self.attrs.pop();
                        self.xforms.pop();
                        self.target.object_end(loc);
                    }
                }
            }
            "ObjectInstance" => {
                let n = self.string("a quoted object name")?;
                if self.allowed(name, World, loc) {
                    self.target.object_instance(&n, loc);
                }
            }
            "Include" | "Import" => {
                let t = self.expect("a quoted file name")?;
                let TokKind::Str { .. } = t.kind else {
                    let msg = format!(
                        "expected a quoted file name after {name}, found {}",
                        self.describe(&t)
                    );
                    return Err(self.diag_at(t.at, true, msg));
                };
                let file = self.lx().string_value(&t).into_owned();
                let at = self.lx().loc(t.at);
                self.include(&file, &at)?;
            }
            "SurfaceIntegrator" | "VolumeIntegrator" | "Volume" | "Renderer" => {
                let msg = format!(
                    "\"{name}\" is pbrt-v2 syntax, not pbrt-v3 (use \"Integrator\" or \"MakeNamedMedium\")"
                );
                return Err(self.diag_at(tok.at, true, msg));
            }
            _ => {
                let msg = if lexer::parse_f32(name).is_some() {
                    format!("expected a directive, found number \"{name}\"")
                } else {
                    format!("unknown directive \"{}\"", lexer::shorten(name))
                };
                return Err(self.diag_at(tok.at, true, msg));
            }
        }
        Ok(())
    }

    /// Pushes the file `name` (relative to the current file's directory).
    fn include(&mut self, name: &str, at: &Loc) -> PResult<()> {
        let path = at.dir().join(name);
        if self.stack.len() >= MAX_INCLUDE_DEPTH {
            let msg = format!("Include nested more than {MAX_INCLUDE_DEPTH} levels deep");
            return Err(self.diag(at, true, msg));
        }
        let file = match source::open_regular_file(&path) {
            Ok(file) => file,
            Err(e) => {
                let msg = format!("cannot open included file \"{}\": {e}", path.display());
                return Err(self.diag(at, true, msg));
            }
        };
        let canonical = std::fs::canonicalize(&path).ok();
        if canonical.is_some() && self.stack.iter().any(|f| f.canonical == canonical) {
            let msg = format!(
                "Include cycle: \"{}\" is already being read",
                path.display()
            );
            return Err(self.diag(at, true, msg));
        }
        let dir = path.parent().map_or_else(PathBuf::new, Path::to_path_buf);
        self.stack.push(Frame {
            lx: Lexer::reading(Window::file(
                Arc::new(SourceFile::on_disk(path, dir)),
                file,
                self.window,
            )),
            included_from: Some(at.clone()),
            canonical,
        });
        Ok(())
    }

    /// The parameter list after a directive: `"type name" value` pairs.
    fn params(&mut self) -> PResult<ParamSet> {
        let mut ps = ParamSet::new();
        loop {
            let decl = match self.next()? {
                Some(
                    t @ Token {
                        kind: TokKind::Str { .. },
                        ..
                    },
                ) => t,
                Some(t) => {
                    self.lx().unread(t);
                    return Ok(ps);
                }
                None => return Ok(ps),
            };
            let decl_text = self.lx().string_value(&decl).into_owned();
            let loc = self.lx().loc(decl.at);
            let mut parts = decl_text.split([' ', '\t']).filter(|s| !s.is_empty());
            let (ty_name, name) = (parts.next(), parts.next());
            let ty = ty_name.and_then(ParamType::from_name);
            let values = self.values(ty, &decl_text)?;
            match (ty_name, ty, name) {
                (None, ..) => self.warn(&loc, "parameter declaration \"\" has no type; skipped"),
                (Some(t), None, _) => {
                    let msg = match name {
                        Some(n) => {
                            format!("unknown parameter type \"{t}\"; parameter \"{n}\" skipped")
                        }
                        None => format!("unknown parameter type \"{t}\"; parameter skipped"),
                    };
                    self.warn(&loc, msg);
                }
                (Some(t), Some(_), None) => {
                    self.warn(&loc, format!("parameter \"{t}\" has no name; skipped"));
                }
                (_, Some(ty), Some(name)) => {
                    if let Some(v) = self.make_value(ty, name, values, &loc) {
                        ps.push(Param::new(name, v, loc));
                    }
                }
            }
        }
    }

    /// Reads one value or a bracketed list. Numbers for integer parameters
    /// go straight into a `Vec<i32>`, other numbers into a `Vec<f32>`;
    /// nothing is stored for an unknown type.
    fn values(&mut self, ty: Option<ParamType>, decl: &str) -> PResult<Values> {
        let what = format!("a value for parameter \"{decl}\"");
        let first = self.expect(&what)?;
        let mut vals = Values::Empty;
        match first.kind {
            TokKind::LBracket => {
                // Located now: the window will have moved on if the list is never closed.
                let open = self.lx().loc(first.at);
                loop {
                    // Plain numeric lists (the bulk of big meshes) take the token-free fast path
                    if matches!(vals, Values::Empty | Values::Ints(_) | Values::Floats(_))
                        && ty.is_some_and(|t| {
                            !matches!(
                                t,
                                ParamType::String
                                    | ParamType::Texture
                                    | ParamType::Bool
                                    | ParamType::Spectrum
                            )
                        })
                    {
                        let is_int = ty == Some(ParamType::Integer);
                        let (mut floats, mut ints) =
                            match std::mem::replace(&mut vals, Values::Empty) {
                                Values::Floats(v) => (v, None),
                                Values::Ints(v) => (Vec::new(), Some(v)),
                                _ => (Vec::new(), is_int.then(Vec::new)),
                            };
                        let closed = self.lx().scan_numbers(&mut floats, ints.as_mut());
                        vals = match ints {
                            Some(v) if !v.is_empty() => Values::Ints(v),
                            _ if !floats.is_empty() => Values::Floats(floats),
                            _ => Values::Empty,
                        };
                        if closed {
                            break;
                        }
                    }
                    let Some(t) = self.next()? else {
                        return Err(self.diag(&open, true, "unclosed '[': missing ']'"));
                    };
                    match t.kind {
                        TokKind::RBracket => break,
                        TokKind::LBracket => {
                            return Err(self.diag_at(
                                t.at,
                                true,
                                "unexpected '[' inside a parameter list",
                            ));
                        }
                        _ => self.value(ty, &t, &mut vals)?,
                    }
                }
            }
            TokKind::RBracket => {
                return Err(self.diag_at(
                    first.at,
                    true,
                    format!("unexpected ']': expected {what}"),
                ));
            }
            _ => self.value(ty, &first, &mut vals)?,
        }
        Ok(vals)
    }

    fn value(&mut self, ty: Option<ParamType>, t: &Token, vals: &mut Values) -> PResult<()> {
        let Some(ty) = ty else {
            return Ok(());
        };
        let lx = &self.stack.last().expect("include stack is non-empty").lx;
        let text = lx.text(t);
        let is_string = matches!(t.kind, TokKind::Str { .. })
            || (ty == ParamType::Bool && matches!(text, "true" | "false"));
        match (is_string, &mut *vals) {
            (true, Values::Empty) => *vals = Values::Strings(vec![lx.string_value(t).into_owned()]),
            (true, Values::Strings(v)) => v.push(lx.string_value(t).into_owned()),
            (false, Values::Strings(_)) | (true, _) => {
                return Err(self.diag_at(
                    t.at,
                    true,
                    "mixed string and numeric values in a parameter list",
                ));
            }
            (false, _) if ty == ParamType::Integer => {
                let Some(x) = lexer::parse_i32(text) else {
                    return Err(self.bad_number(t));
                };
                match vals {
                    Values::Ints(v) => v.push(x),
                    _ => *vals = Values::Ints(vec![x]),
                }
            }
            (false, _) => {
                let Some(x) = lexer::parse_f32(text) else {
                    return Err(self.bad_number(t));
                };
                match vals {
                    Values::Floats(v) => v.push(x),
                    _ => *vals = Values::Floats(vec![x]),
                }
            }
        }
        Ok(())
    }

    fn bad_number(&mut self, t: &Token) -> Diagnostic {
        let text = self.lx().text(t).to_string();
        let msg = if text.starts_with(|c: char| c.is_ascii_uppercase()) {
            format!("expected a parameter value, found \"{text}\" (a missing value before a directive?)")
        } else {
            lexer::number_error(&text)
        };
        self.diag_at(t.at, true, msg)
    }

    /// Checks counts and kinds as pbrt-v3's `AddParam`; `None` (after a
    /// warning) if the parameter is dropped.
    fn make_value(
        &mut self,
        ty: ParamType,
        name: &str,
        values: Values,
        loc: &Loc,
    ) -> Option<ParamValue> {
        let wants_strings = matches!(ty, ParamType::String | ParamType::Bool | ParamType::Texture);
        let (mut nums, ints, strs) = match values {
            Values::Empty => (Vec::new(), Vec::new(), Vec::new()),
            Values::Floats(f) => (f, Vec::new(), Vec::new()),
            Values::Ints(i) => (Vec::new(), i, Vec::new()),
            Values::Strings(s) => (Vec::new(), Vec::new(), s),
        };
        let got_numbers = !nums.is_empty() || !ints.is_empty();
        if wants_strings && got_numbers {
            let msg = format!(
                "expected string values for parameter \"{name}\" of type \"{}\"; ignoring it",
                ty.name()
            );
            self.warn(loc, msg);
            return None;
        }
        if !wants_strings && ty != ParamType::Spectrum && !strs.is_empty() {
            let msg = format!(
                "expected numeric values for parameter \"{name}\" of type \"{}\"; ignoring it",
                ty.name()
            );
            self.warn(loc, msg);
            return None;
        }
        let arity = ty.arity();
        if arity > 1 && nums.len() % arity != 0 {
            let extra = nums.len() % arity;
            let msg = format!(
                "parameter \"{name}\" of type \"{}\" needs a multiple of {arity} values; ignoring the last {extra}",
                ty.name()
            );
            self.warn(loc, msg);
            nums.truncate(nums.len() - extra);
        }
        nums.shrink_to_fit();
        Some(match ty {
            ParamType::Integer => ParamValue::Integer(ints),
            ParamType::Float => ParamValue::Float(nums),
            ParamType::Point2 => ParamValue::Point2(nums),
            ParamType::Vector2 => ParamValue::Vector2(nums),
            ParamType::Point3 => ParamValue::Point3(nums),
            ParamType::Vector3 => ParamValue::Vector3(nums),
            ParamType::Normal => ParamValue::Normal(nums),
            ParamType::Rgb => ParamValue::Rgb(nums),
            ParamType::Xyz => ParamValue::Xyz(nums),
            ParamType::Blackbody => ParamValue::Blackbody(nums),
            ParamType::Spectrum if !strs.is_empty() => {
                let files = strs.iter().map(|f| self.spectrum_file(f, loc)).collect();
                ParamValue::SpectrumFiles(files)
            }
            ParamType::Spectrum => ParamValue::Spectrum(nums.chunks_exact(2).map(|p| (p[0], p[1])).collect()),
            ParamType::String => ParamValue::String(strs),
            ParamType::Texture => {
                if strs.len() != 1 {
                    self.warn(loc, format!("texture parameter \"{name}\" needs exactly one texture name; ignoring it"));
                    return None;
                }
                ParamValue::Texture(strs.into_iter().next().unwrap_or_default())
            }
            ParamType::Bool => ParamValue::Bool(
                strs.iter()
                    .map(|s| match s.as_str() {
                        "true" => true,
                        "false" => false,
                        other => {
                            let msg = format!("value \"{other}\" unknown for bool parameter \"{name}\"; using \"false\"");
                            self.warn(loc, msg);
                            false
                        }
                    })
                    .collect(),
            ),
        })
    }

    /// Reads a spectrum file relative to the scene file's directory.
    fn spectrum_file(&mut self, name: &str, loc: &Loc) -> SpectrumFile {
        let path = loc.dir().join(name);
        let nums = read_regular_file(&path)
            .map_err(|e| e.to_string())
            .map(|b| String::from_utf8_lossy(&b).into_owned())
            .and_then(|t| {
                lexer::parse_number_file(&t).ok_or_else(|| "not a list of numbers".to_string())
            });
        let samples = match nums {
            Ok(mut n) => {
                if n.len() % 2 != 0 {
                    self.warn(
                        loc,
                        format!(
                            "extra value in spectrum file \"{}\"; ignoring it",
                            path.display()
                        ),
                    );
                    n.pop();
                }
                n.chunks_exact(2).map(|p| (p[0], p[1])).collect()
            }
            Err(e) => {
                self.warn(
                    loc,
                    format!(
                        "unable to read spectrum file \"{}\" ({e}); using black",
                        path.display()
                    ),
                );
                Vec::new()
            }
        };
        SpectrumFile { path, samples }
    }
}

/// Reads a file, refusing devices and pipes (`/dev/zero` would never end).
pub(crate) fn read_regular_file(path: &Path) -> std::io::Result<Vec<u8>> {
    if !std::fs::metadata(path)?.is_file() {
        return Err(std::io::Error::other("not a regular file"));
    }
    std::fs::read(path)
}
