//! OpenCRG modifiers (`$ROAD_CRG_MODS`) applied as the ASAM C library applies them.
//!
//! Applications of the C library (its demos, Chrono, VTD) load a file and then call
//! `crgCheck` and `crgDataSetModifiersApply`. The modifier list they apply is the
//! library's default list, set by `crgDataSetCreate` (`crgOptionSetDefaultModifiers`):
//! `grid_nan_mode = 2` (keep the last value) and the reference point moved to
//! `x = y = z = 0`, `phi = 0`; a `$ROAD_CRG_MODS` block replaces that whole list
//! (`setSection` clears it, an empty block leaves none). `crgCheck` (`crgCheckMods`)
//! completes the list: a reference point without `refpoint_u[_fraction]` or
//! `refpoint_v[_fraction]` gets fraction 0, i.e. **the start of the right edge** (v at
//! its lowest) goes to the target point. So by default a road's right edge starts at the
//! origin, heading +x, at height 0.
//!
//! [`Modifiers`] holds that list; [`Modifiers::scale_and_fill`] and
//! [`Modifiers::place`] apply it in the C library's order (`crgDataSetModifiersApply`):
//!
//! 1. scale z of the grid (`scale_z_grid`, in f32 as the grid), the slope
//!    (`scale_slope`), the banking (`scale_banking`), the length (`scale_length`: the u
//!    increment), the width (`scale_width`: the long-section positions) and the heading
//!    changes (`scale_curvature`: `phi_i = phi_0 + k·(phi_i − phi_0)`); a scaled length
//!    or curvature drops REFERENCE_LINE_END_X/Y, a scaled slope or length END_Z, as the
//!    C library marks them invalid;
//! 2. NaN grid values by `grid_nan_mode` (`crgLoaderHandleNaNs`): 0 keeps them, 1 sets
//!    them to `grid_nan_offset`, 2 copies the value to the right (lower v) or, where
//!    there is none, to the left, adding `grid_nan_offset` once per sweep;
//! 3. the reference line and its z are integrated again from the scaled data (the
//!    caller's usual preparation, `crgLoaderPrepareData`);
//! 4. the road moved (`crgDataApplyTransformations`): either the reference point (u, v)
//!    — `refpoint_u` or `refpoint_u_fraction` (+ `refpoint_u_offset`) of the u range,
//!    `refpoint_v` or `refpoint_v_fraction` (+ `refpoint_v_offset`) of the v range as the
//!    C library holds it (LONG_SECTION_V_RIGHT..LEFT, see [`c_v_range`]) — goes to
//!    `refpoint_x/y/z` with the heading there (`crgEvaluv2pk`) turned to `refpoint_phi`;
//!    or, without a reference point, the line is turned by `refline_offset_phi` about
//!    its start (or `refline_rotcenter_x/y`) and shifted by `refline_offset_x/y/z`.
//!    Points are rotated as the C library's `rotatePoint` (atan2, distance, cos/sin).
//!
//! Values are read as the C library reads them (`atof`, `atoi` for `grid_nan_mode`):
//! the leading number of the text; a value with no leading number is an error here
//! (the C library would read 0), as is one out of a physical range the C library does
//! not check (positions and offsets ±1e7 m, angles ±1e3 rad, scales ±1e3, length and
//! width scales 1e-3..1e3, `grid_nan_offset` ±1e3 m). Refused as `crgCheckMods` refuses them: a reference
//! point together with reference-line offsets, `refpoint_u` with `refpoint_u_fraction`
//! (or v likewise), `scale_length`/`scale_width` ≤ 0, `grid_nan_mode` other than 0, 1,
//! 2, and `grid_nan_offset` without `grid_nan_mode` or with mode 0.
//!
//! With `$ROAD_CRG_FILE` references the blocks combine as the C loader reads them
//! (depth first, in file order): a block of the top file always replaces the list; a
//! block of a referenced file only if no block was read before, and only that file's
//! later entries then add to it.
//!
//! NaNs the modifiers leave (mode 0, no `grid_nan_mode`, or a cross section without any
//! valid value) are filled afterwards by the reader's nearest-value rule: the C library
//! returns NaN there, which no vehicle can drive on.

use std::path::Path;

use crate::input::InputError;

/// How an OpenCRG road is placed (road file key `surface.modifiers`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum CrgModifiers {
    /// As applications of the C library place it (the default): the library's default
    /// modifiers, or the file's `$ROAD_CRG_MODS` block, checked and applied.
    #[default]
    Library,
    /// No modifiers: the file's own x-y-z frame (`$ROAD_CRG_MODS` is read and checked
    /// for known keys but not applied; NaNs filled by the nearest valid value along v).
    None,
}

/// The modifier keys, in `$ROAD_CRG_MODS` spelling (upper case).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(usize)]
pub(super) enum Key {
    ScaleZ,
    ScaleSlope,
    ScaleBank,
    ScaleLength,
    ScaleWidth,
    ScaleCurvature,
    NanMode,
    NanOffset,
    RefPointV,
    RefPointVFrac,
    RefPointVOffset,
    RefPointU,
    RefPointUFrac,
    RefPointUOffset,
    RefPointX,
    RefPointY,
    RefPointZ,
    RefPointPhi,
    OffsetX,
    OffsetY,
    OffsetZ,
    OffsetPhi,
    RotCenterX,
    RotCenterY,
}

const KEYS: [(Key, &str); 24] = [
    (Key::ScaleZ, "SCALE_Z_GRID"),
    (Key::ScaleSlope, "SCALE_SLOPE"),
    (Key::ScaleBank, "SCALE_BANKING"),
    (Key::ScaleLength, "SCALE_LENGTH"),
    (Key::ScaleWidth, "SCALE_WIDTH"),
    (Key::ScaleCurvature, "SCALE_CURVATURE"),
    (Key::NanMode, "GRID_NAN_MODE"),
    (Key::NanOffset, "GRID_NAN_OFFSET"),
    (Key::RefPointV, "REFPOINT_V"),
    (Key::RefPointVFrac, "REFPOINT_V_FRACTION"),
    (Key::RefPointVOffset, "REFPOINT_V_OFFSET"),
    (Key::RefPointU, "REFPOINT_U"),
    (Key::RefPointUFrac, "REFPOINT_U_FRACTION"),
    (Key::RefPointUOffset, "REFPOINT_U_OFFSET"),
    (Key::RefPointX, "REFPOINT_X"),
    (Key::RefPointY, "REFPOINT_Y"),
    (Key::RefPointZ, "REFPOINT_Z"),
    (Key::RefPointPhi, "REFPOINT_PHI"),
    (Key::OffsetX, "REFLINE_OFFSET_X"),
    (Key::OffsetY, "REFLINE_OFFSET_Y"),
    (Key::OffsetZ, "REFLINE_OFFSET_Z"),
    (Key::OffsetPhi, "REFLINE_OFFSET_PHI"),
    (Key::RotCenterX, "REFLINE_ROTCENTER_X"),
    (Key::RotCenterY, "REFLINE_ROTCENTER_Y"),
];

impl Key {
    fn name(self) -> &'static str {
        KEYS[self as usize].1
    }
}

/// One `KEY = value` line of a `$ROAD_CRG_MODS` block.
#[derive(Debug, Clone)]
pub(super) struct Entry {
    key: Key,
    value: f64,
    text: String,
    line: usize,
}

/// The leading decimal number of `s` as C's `atof` reads it (after blanks: sign, digits,
/// point, digits, exponent), or `None` if there is none. Fortran `D` exponents count.
fn leading_number(s: &str) -> Option<f64> {
    let t = s.trim_start();
    let b = t.as_bytes();
    let mut i = 0;
    if i < b.len() && (b[i] == b'+' || b[i] == b'-') {
        i += 1;
    }
    let d0 = i;
    while i < b.len() && b[i].is_ascii_digit() {
        i += 1;
    }
    let mut digits = i - d0;
    if i < b.len() && b[i] == b'.' {
        i += 1;
        let f0 = i;
        while i < b.len() && b[i].is_ascii_digit() {
            i += 1;
        }
        digits += i - f0;
    }
    if digits == 0 {
        return None;
    }
    let mantissa_end = i;
    if i < b.len() && matches!(b[i], b'e' | b'E' | b'd' | b'D') {
        let mut j = i + 1;
        if j < b.len() && (b[j] == b'+' || b[j] == b'-') {
            j += 1;
        }
        let e0 = j;
        while j < b.len() && b[j].is_ascii_digit() {
            j += 1;
        }
        if j > e0 {
            i = j;
        }
    }
    let end = if i > mantissa_end { i } else { mantissa_end };
    t[..end].replace(['d', 'D'], "e").parse().ok()
}

/// The leading integer of `s` as C's `atoi` reads it.
fn leading_int(s: &str) -> Option<i64> {
    let t = s.trim_start();
    let b = t.as_bytes();
    let mut i = usize::from(!b.is_empty() && (b[0] == b'+' || b[0] == b'-'));
    let d0 = i;
    while i < b.len() && b[i].is_ascii_digit() {
        i += 1;
    }
    (i > d0).then(|| t[..i].parse().unwrap_or(i64::MAX))
}

/// Parse one `$ROAD_CRG_MODS` line (`key` upper case, `text` without comment).
pub(super) fn parse_entry(
    key: &str,
    text: &str,
    line: usize,
    path: &Path,
) -> Result<Entry, InputError> {
    let invalid = |reason: &str| InputError::Invalid {
        path: path.to_path_buf(),
        key: format!("line {line} `{key}` ($ROAD_CRG_MODS)"),
        value: format!("\"{text}\""),
        reason: reason.into(),
    };
    let Some(&(k, _)) = KEYS.iter().find(|(_, n)| *n == key) else {
        return Err(invalid("unknown $ROAD_CRG_MODS key"));
    };
    let value = if k == Key::NanMode {
        match leading_int(text) {
            Some(m @ 0..=2) => m as f64,
            Some(_) => {
                return Err(invalid(
                    "grid_nan_mode is 0 (keep NaN), 1 (set to grid_nan_offset) or 2 (keep \
                     the last value)",
                ));
            }
            None => return Err(invalid("not a number")),
        }
    } else {
        match leading_number(text) {
            Some(x) if x.is_finite() => x,
            Some(_) => return Err(invalid("not a finite number")),
            None => return Err(invalid("not a number")),
        }
    };
    // Physical ranges (the C library has none): beyond them the placed road's
    // coordinates lose their precision or overflow.
    let (limit, what) = match k {
        Key::ScaleZ | Key::ScaleSlope | Key::ScaleBank | Key::ScaleCurvature => {
            (1e3, "a scale factor within ±1e3")
        }
        Key::ScaleLength | Key::ScaleWidth => (1e3, "a scale factor within 1e-3..1e3"),
        Key::RefPointPhi | Key::OffsetPhi => (1e3, "an angle within ±1e3 rad"),
        Key::RefPointUFrac | Key::RefPointVFrac => (1e3, "a fraction within ±1e3"),
        Key::NanMode => (2.0, ""),
        Key::NanOffset => (1e3, "a height offset within ±1e3 m"),
        _ => (1e7, "a position or offset within ±1e7 m"),
    };
    if value.abs() > limit {
        return Err(invalid(&format!("out of range: expected {what}")));
    }
    if matches!(k, Key::ScaleLength | Key::ScaleWidth) && value < 1e-3 {
        return Err(invalid(if value <= 0.0 {
            "must be positive (crgCheckMods refuses a length or width scale ≤ 0)"
        } else {
            "out of range: expected a scale factor within 1e-3..1e3"
        }));
    }
    Ok(Entry {
        key: k,
        value,
        text: text.to_string(),
        line,
    })
}

/// The `$ROAD_CRG_MODS` blocks of a file and of the files it references, in the order
/// the C loader reads them, each with its file depth (0 = the file loaded).
#[derive(Debug, Clone, Default)]
pub(super) struct FileMods {
    blocks: Vec<(usize, Vec<Entry>)>,
    /// Blocks of this file before its `$ROAD_CRG_FILE` block (the C loader reads the
    /// referenced file when that block ends).
    before_include: usize,
    include_seen: bool,
}

impl FileMods {
    /// A `$ROAD_CRG_MODS` line opens a block.
    pub(super) fn start_block(&mut self) {
        self.blocks.push((0, Vec::new()));
        if !self.include_seen {
            self.before_include = self.blocks.len();
        }
    }

    /// The `$ROAD_CRG_FILE` block starts: later blocks come after the referenced file.
    pub(super) fn mark_include(&mut self) {
        self.include_seen = true;
    }

    /// Add an entry to the open block; a key given twice in one block is an error.
    pub(super) fn push(&mut self, e: Entry, path: &Path) -> Result<(), InputError> {
        let Some((_, block)) = self.blocks.last_mut() else {
            unreachable!("entries are pushed inside a block");
        };
        if let Some(prev) = block.iter().find(|p| p.key == e.key) {
            return Err(InputError::Invalid {
                path: path.to_path_buf(),
                key: format!("line {} `{}` ($ROAD_CRG_MODS)", e.line, e.key.name()),
                value: format!("\"{}\"", e.text),
                reason: format!(
                    "given twice in the block (first at line {}); the C library would keep \
                     the last silently",
                    prev.line
                ),
            });
        }
        block.push(e);
        Ok(())
    }

    /// The blocks of `outer` (which references the file of `inner`) around `inner`'s.
    pub(super) fn nest(outer: Self, inner: Self) -> Self {
        let mut blocks = Vec::with_capacity(outer.blocks.len() + inner.blocks.len());
        let mut outer_blocks = outer.blocks.into_iter();
        blocks.extend(outer_blocks.by_ref().take(outer.before_include));
        blocks.extend(inner.blocks.into_iter().map(|(d, b)| (d + 1, b)));
        blocks.extend(outer_blocks);
        Self {
            blocks,
            before_include: outer.before_include,
            include_seen: true,
        }
    }

    /// The list the C loader leaves (`setSection`, `decodeHdrOpMod`): the library's
    /// default list, replaced by the blocks read.
    fn list(&self) -> [Option<f64>; 24] {
        let mut l = [None; 24];
        l[Key::NanMode as usize] = Some(2.0);
        for k in [
            Key::RefPointX,
            Key::RefPointY,
            Key::RefPointZ,
            Key::RefPointPhi,
        ] {
            l[k as usize] = Some(0.0);
        }
        let mut level: Option<usize> = None;
        for (depth, block) in &self.blocks {
            if *depth == 0 || level.is_none() {
                l = [None; 24];
                level = Some(*depth);
            }
            if *depth == 0 || level == Some(*depth) {
                for e in block {
                    l[e.key as usize] = Some(e.value);
                }
            }
        }
        l
    }

    /// The checked modifier list (`crgCheckMods`); `path` names the file in errors.
    pub(super) fn resolve(&self, path: &Path) -> Result<Modifiers, InputError> {
        let mut l = self.list();
        let err = |key: &str, value: String, reason: &str| InputError::Invalid {
            path: path.to_path_buf(),
            key: format!("{key} ($ROAD_CRG_MODS)"),
            value,
            reason: reason.into(),
        };
        let is = |l: &[Option<f64>; 24], k: Key| l[k as usize].is_some();
        if let Some(off) = l[Key::NanOffset as usize] {
            match l[Key::NanMode as usize] {
                None => {
                    return Err(err(
                        "GRID_NAN_OFFSET",
                        off.to_string(),
                        "given without GRID_NAN_MODE: crgCheckMods refuses it (give \
                         GRID_NAN_MODE = 1 or 2)",
                    ));
                }
                Some(m) if m < 0.5 => {
                    return Err(err(
                        "GRID_NAN_OFFSET",
                        off.to_string(),
                        "useless with GRID_NAN_MODE = 0 (NaNs kept): crgCheckMods refuses it",
                    ));
                }
                Some(_) => {}
            }
        }
        let offsets = [Key::OffsetPhi, Key::OffsetX, Key::OffsetY, Key::OffsetZ];
        let refs = [
            Key::RefPointUFrac,
            Key::RefPointU,
            Key::RefPointVFrac,
            Key::RefPointV,
            Key::RefPointX,
            Key::RefPointY,
            Key::RefPointZ,
            Key::RefPointPhi,
        ];
        let by_off = offsets.iter().any(|&k| is(&l, k));
        let by_ref = refs.iter().any(|&k| is(&l, k));
        if by_off && by_ref {
            let r = refs.iter().find(|&&k| is(&l, k)).map_or("", |k| k.name());
            let o = offsets
                .iter()
                .find(|&&k| is(&l, k))
                .map_or("", |k| k.name());
            return Err(err(
                &format!("{r} with {o}"),
                "both".into(),
                "a reference point (REFPOINT_*) and reference-line offsets (REFLINE_OFFSET_*) \
                 together: crgCheckMods refuses them (place the road one way; note that the \
                 library's default list already holds a reference point only if the file has \
                 no $ROAD_CRG_MODS block)",
            ));
        }
        if by_off {
            for k in offsets {
                l[k as usize].get_or_insert(0.0);
            }
        }
        if by_ref {
            for (abs, frac) in [
                (Key::RefPointU, Key::RefPointUFrac),
                (Key::RefPointV, Key::RefPointVFrac),
            ] {
                if is(&l, abs) && is(&l, frac) {
                    return Err(err(
                        abs.name(),
                        format!("{} and {}", abs.name(), frac.name()),
                        "only one of the absolute position and the fraction may be given \
                         (crgCheckMods)",
                    ));
                }
                if !is(&l, abs) {
                    l[frac as usize].get_or_insert(0.0);
                }
            }
            for k in [
                Key::RefPointUOffset,
                Key::RefPointVOffset,
                Key::RefPointX,
                Key::RefPointY,
                Key::RefPointZ,
                Key::RefPointPhi,
            ] {
                l[k as usize].get_or_insert(0.0);
            }
        }
        Ok(Modifiers { l })
    }
}

/// The v range the C library holds (`channelV.info.first/last`), which
/// `refpoint_v_fraction` refers to: LONG_SECTION_V_RIGHT and _LEFT of the header (0 if
/// not given); with `long section at v = …` channels spaced evenly (within 1e-3) the
/// first position replaces RIGHT (`prepareFromPosDef`).
pub(super) fn c_v_range(
    right: Option<f64>,
    left: Option<f64>,
    explicit_v: Option<&[f64]>,
) -> (f64, f64) {
    let mut first = right.unwrap_or(0.0);
    if let Some(v) = explicit_v {
        let d: Vec<f64> = v.windows(2).map(|w| w[1] - w[0]).collect();
        let (lo, hi) = d
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &x| {
                (a.min(x), b.max(x))
            });
        if (hi - lo) / lo < 1e-3 {
            first = v[0];
        }
    }
    (first, left.unwrap_or(0.0))
}

/// The channels the scale modifiers change, before the reference line is integrated.
pub(super) struct Channels<'a> {
    /// Grid, cross section by cross section (`nu × nv`), NaN where missing.
    pub z: &'a mut [f32],
    pub nv: usize,
    /// Slope per cross section (empty without a slope channel) and REFERENCE_LINE_START_S.
    pub slope: &'a mut [f64],
    pub s_start: &'a mut f64,
    /// Banking per cross section (empty without a channel), START_B and END_B.
    pub bank: &'a mut [f64],
    pub b_start: &'a mut f64,
    pub b_end: &'a mut f64,
    pub u_inc: &'a mut f64,
    /// Long-section positions, their uniform spacing if numbered, the C v range.
    pub v: &'a mut [f64],
    pub v_uniform: &'a mut Option<(f64, f64)>,
    pub c_v: &'a mut (f64, f64),
    /// Heading per cross section (empty without a phi channel; index 0 = START_PHI),
    /// the start and end headings.
    pub phi: &'a mut [f64],
    pub phi_first: f64,
    pub phi_last: &'a mut f64,
    /// Whether REFERENCE_LINE_END_X/Y and END_Z still hold.
    pub end_xy: &'a mut bool,
    pub end_z: &'a mut bool,
}

/// A checked modifier list (see the module documentation).
#[derive(Debug, Clone)]
pub(super) struct Modifiers {
    l: [Option<f64>; 24],
}

impl Modifiers {
    fn get(&self, k: Key) -> Option<f64> {
        self.l[k as usize]
    }

    /// The list as (key, value), in `$ROAD_CRG_MODS` spelling.
    pub(super) fn entries(&self) -> Vec<(&'static str, f64)> {
        KEYS.iter()
            .filter_map(|&(k, n)| self.get(k).map(|v| (n, v)))
            .collect()
    }

    /// Steps 1–2 of `crgDataSetModifiersApply`: scale the channels, then treat NaNs.
    pub(super) fn scale_and_fill(&self, c: Channels<'_>) {
        let scale = |data: &mut [f64], f: f64| {
            for x in data.iter_mut().filter(|x| !x.is_nan()) {
                *x *= f;
            }
        };
        if let Some(f) = self.get(Key::ScaleZ) {
            let f = f as f32;
            for z in c.z.iter_mut().filter(|z| !z.is_nan()) {
                *z *= f;
            }
        }
        if let Some(f) = self.get(Key::ScaleSlope) {
            scale(c.slope, f);
            *c.s_start *= f;
            *c.end_z = false;
        }
        if let Some(f) = self.get(Key::ScaleBank) {
            scale(c.bank, f);
            *c.b_start *= f;
            *c.b_end *= f;
        }
        if let Some(f) = self.get(Key::ScaleLength) {
            *c.u_inc *= f;
            *c.end_xy = false;
            *c.end_z = false;
        }
        if let Some(f) = self.get(Key::ScaleWidth) {
            scale(c.v, f);
            if let Some((v0, dv)) = c.v_uniform {
                *v0 *= f;
                *dv *= f;
            }
            c.c_v.0 *= f;
            c.c_v.1 *= f;
        }
        if let Some(k) = self.get(Key::ScaleCurvature) {
            let p0 = c.phi_first;
            for p in c.phi.iter_mut().skip(1) {
                *p = p0 + k * (*p - p0);
            }
            *c.phi_last = c.phi.last().copied().unwrap_or(p0);
            *c.end_xy = false;
        }
        if let Some(mode) = self.get(Key::NanMode) {
            let offset = if mode < 0.5 {
                0.0
            } else {
                self.get(Key::NanOffset).unwrap_or(0.0)
            };
            handle_nans(c.z, c.nv, mode as u8, offset);
        }
    }

    /// Step 4 of `crgDataSetModifiersApply` (`crgDataApplyTransformations`) on a prepared
    /// road; `c_v` is the C library's v range and `u_range` the u range.
    pub(super) fn place(&self, road: &mut super::CrgRoad, c_v: (f64, f64)) {
        let (u_first, u_last) = road.u_range();
        let mut to = [0.0; 3];
        let mut rot_angle = 0.0;
        let mut by_ref = false;
        for (i, k) in [Key::RefPointX, Key::RefPointY, Key::RefPointZ]
            .into_iter()
            .enumerate()
        {
            if let Some(x) = self.get(k) {
                to[i] = x;
                by_ref = true;
            }
        }
        if let Some(p) = self.get(Key::RefPointPhi) {
            rot_angle = p;
            by_ref = true;
        }
        let mut u_pos = u_first;
        let mut v_pos = 0.0;
        if let Some(u) = self.get(Key::RefPointU) {
            u_pos = u;
            by_ref = true;
        }
        if let Some(f) = self.get(Key::RefPointUFrac) {
            u_pos =
                u_first + f * (u_last - u_first) + self.get(Key::RefPointUOffset).unwrap_or(0.0);
            by_ref = true;
        }
        if let Some(v) = self.get(Key::RefPointV) {
            v_pos = v;
            by_ref = true;
        }
        if let Some(f) = self.get(Key::RefPointVFrac) {
            v_pos = c_v.0 + f * (c_v.1 - c_v.0) + self.get(Key::RefPointVOffset).unwrap_or(0.0);
            by_ref = true;
        }
        let from: [f64; 3];
        let center: [f64; 2];
        if by_ref {
            let (x, y) = road.uv_to_xy(u_pos, v_pos);
            from = [x, y, road.height_uv(u_pos, v_pos)];
            rot_angle -= road.heading_uv(u_pos);
            center = [x, y];
        } else {
            let [x0, y0] = road.first;
            center = [
                self.get(Key::RotCenterX).unwrap_or(x0),
                self.get(Key::RotCenterY).unwrap_or(y0),
            ];
            let transform = [Key::OffsetX, Key::OffsetY, Key::OffsetZ, Key::OffsetPhi]
                .iter()
                .any(|&k| self.get(k).is_some());
            if !transform {
                return;
            }
            // `crgDataEvaluv2z(crgData, NULL, 0, 0)`: 0 outside the core area.
            let (v_lo, v_hi) = road.v_range();
            let z0 = if (u_first..=u_last).contains(&0.0) && (v_lo..=v_hi).contains(&0.0) {
                road.height_uv(0.0, 0.0)
            } else {
                0.0
            };
            from = [x0, y0, z0];
            to = [
                self.get(Key::OffsetX).unwrap_or(0.0) + x0,
                self.get(Key::OffsetY).unwrap_or(0.0) + y0,
                self.get(Key::OffsetZ).unwrap_or(0.0) + z0,
            ];
            rot_angle = self.get(Key::OffsetPhi).unwrap_or(0.0);
        }
        road.transform(
            center,
            rot_angle,
            [to[0] - from[0], to[1] - from[1], to[2] - from[2]],
        );
    }
}

/// `rotatePoint` of the C library: (x, y) turned by `angle` about `c`.
pub(super) fn rotate_point(p: &mut [f64; 2], c: [f64; 2], angle: f64) {
    let (dx, dy) = (p[0] - c[0], p[1] - c[1]);
    let a = dy.atan2(dx) + angle;
    let dist = (dx * dx + dy * dy).sqrt();
    *p = [c[0] + dist * a.cos(), c[1] + dist * a.sin()];
}

/// `crgLoaderHandleNaNs`: mode 0 keeps NaNs, 1 sets them to `offset`, 2 copies the right
/// neighbour (lower v) in a sweep to the left, then the left neighbour in a sweep to the
/// right, adding `offset` to the first copy of each sweep (the flag of the first sweep
/// carries over from the previous cross section, as in the C code).
fn handle_nans(z: &mut [f32], nv: usize, mode: u8, offset: f64) {
    let off = offset as f32;
    let mut applied = false;
    for row in z.chunks_exact_mut(nv) {
        for v in 1..nv {
            if row[v].is_nan() {
                match mode {
                    1 => row[v] = off,
                    2 => {
                        row[v] = row[v - 1];
                        if !row[v].is_nan() && !applied {
                            row[v] += off;
                            applied = true;
                        }
                    }
                    _ => {}
                }
            }
        }
        applied = false;
        for v in (1..nv).rev() {
            if row[v - 1].is_nan() && !row[v].is_nan() {
                match mode {
                    1 => row[v - 1] = off,
                    2 => {
                        row[v - 1] = row[v];
                        if !applied {
                            row[v - 1] += off;
                            applied = true;
                        }
                    }
                    _ => {}
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_are_read_as_atof_and_atoi_read_them() {
        assert_eq!(leading_number(" 2.000000000+e00"), Some(2.0));
        assert_eq!(leading_number("1.5e3 m"), Some(1500.0));
        assert_eq!(leading_number("-.5D-1"), Some(-0.05));
        assert_eq!(leading_number("1e"), Some(1.0));
        assert_eq!(leading_number("abc"), None);
        assert_eq!(leading_number("."), None);
        assert_eq!(leading_int("2.000000000+e00"), Some(2));
        assert_eq!(leading_int("+1"), Some(1));
        assert_eq!(leading_int("x"), None);
    }

    #[test]
    fn nan_mode_2_copies_the_right_neighbour_then_the_left_one() {
        let n = f32::NAN;
        // v ascending: NaN at the right edge takes the first valid value to its left;
        // inner and left NaNs take the value to their right.
        let mut z = vec![n, 1.0, n, n, 4.0, n];
        handle_nans(&mut z, 6, 2, 0.0);
        assert_eq!(z, vec![1.0, 1.0, 1.0, 1.0, 4.0, 4.0]);
        let mut z = vec![n, 1.0, n, 3.0];
        handle_nans(&mut z, 4, 1, 0.5);
        assert_eq!(z, vec![0.5, 1.0, 0.5, 3.0]);
        let mut z = vec![n, 1.0, n, 3.0];
        handle_nans(&mut z, 4, 0, 0.0);
        assert!(z[0].is_nan() && z[2].is_nan());
    }

    #[test]
    fn blocks_combine_as_the_c_loader_reads_them() {
        let p = Path::new("t.crg");
        let e = |k: &str, v: &str| parse_entry(k, v, 1, p).unwrap();
        // No block: the library's defaults, completed by the check.
        let m = FileMods::default().resolve(p).unwrap();
        assert_eq!(m.get(Key::RefPointUFrac), Some(0.0));
        assert_eq!(m.get(Key::RefPointVFrac), Some(0.0));
        assert_eq!(m.get(Key::NanMode), Some(2.0));
        // An empty block clears everything.
        let mut f = FileMods::default();
        f.start_block();
        assert!(f.resolve(p).unwrap().entries().is_empty());
        // A referenced file's block applies when the top file has none...
        let mut inner = FileMods::default();
        inner.start_block();
        inner.push(e("SCALE_Z_GRID", "2"), p).unwrap();
        let mut outer = FileMods::default();
        outer.mark_include();
        let m = FileMods::nest(outer, inner.clone()).resolve(p).unwrap();
        assert_eq!(m.entries(), vec![("SCALE_Z_GRID", 2.0)]);
        // ...and is replaced by the top file's, before or after the reference.
        for before in [true, false] {
            let mut outer = FileMods::default();
            if !before {
                outer.mark_include();
            }
            outer.start_block();
            outer.push(e("REFPOINT_X", "1"), p).unwrap();
            if before {
                outer.mark_include();
            }
            let m = FileMods::nest(outer, inner.clone()).resolve(p).unwrap();
            assert_eq!(m.get(Key::ScaleZ), None);
            assert_eq!(m.get(Key::RefPointX), Some(1.0));
        }
        // Twice in one block, both placements, a useless NaN offset: refused.
        let mut f = FileMods::default();
        f.start_block();
        f.push(e("REFPOINT_X", "1"), p).unwrap();
        assert!(f.push(e("REFPOINT_X", "2"), p).is_err());
        f.push(e("REFLINE_OFFSET_Z", "1"), p).unwrap();
        assert!(f.resolve(p).is_err());
        let mut f = FileMods::default();
        f.start_block();
        f.push(e("GRID_NAN_OFFSET", "0.1"), p).unwrap();
        assert!(f.resolve(p).is_err());
        assert!(parse_entry("GRID_NAN_MODE", "3", 1, p).is_err());
        assert!(parse_entry("SCALE_WIDTH", "0", 1, p).is_err());
        assert!(parse_entry("SCALE_LENGTH", "1e-300", 1, p).is_err());
        assert!(parse_entry("REFPOINT_X", "1e300", 1, p).is_err());
        assert!(parse_entry("REFPOINT_PHI", "-1e9", 1, p).is_err());
        assert!(parse_entry("REFPOINT_X", "east", 1, p).is_err());
    }
}
