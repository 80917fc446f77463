//! OpenCRG reader: the C library's outputs with its modifiers applied on the ASAM samples
//! (committed), hand-made samples in tests/data/crg with hand-computed heights (in their
//! own frame, `CrgModifiers::None`), malformed variants, the CLI end to end, and
//! (ignored, by hand) the C library's outputs without modifiers.

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use vsasim::road::{CrgModifiers, CrgRoad};

fn data(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data/crg")
        .join(name)
}

/// A hand-made sample in its own frame (no modifiers).
fn load(name: &str) -> CrgRoad {
    CrgRoad::load_with(&data(name), CrgModifiers::None).unwrap_or_else(|e| panic!("{name}: {e}"))
}

#[track_caller]
fn close(got: f64, want: f64, tol: f64) {
    assert!(
        (got - want).abs() <= tol,
        "got {got}, want {want} (difference {:e}, tolerance {tol:e})",
        got - want
    );
}

// ---------------------------------------------------------------------------------------
// Reference outputs of the C library (by hand: `cargo test --release --test road_crg --
// --ignored --nocapture`).

/// `key=value` tokens of a reference line.
fn fields(line: &str) -> HashMap<&str, f64> {
    line.split_whitespace()
        .filter_map(|t| t.split_once('='))
        .map(|(k, v)| {
            (
                k,
                if v == "NaN" || v == "ERR" {
                    f64::NAN
                } else {
                    v.parse().unwrap_or(f64::NAN)
                },
            )
        })
        .collect()
}

/// Largest difference to the C library with its modifiers applied (m, rad).
const MODS_TOL: f64 = 1e-9;

/// The C library with modifiers applied as its applications apply them (crgCheck, then
/// crgDataSetModifiersApply with the library's default list or the file's
/// `$ROAD_CRG_MODS`): every ASAM text sample (tests/data/crg/crg-txt) and our modifier
/// samples (tests/data/crg/crg-mods, each an ASAM sample under a `$ROAD_CRG_MODS` block),
/// and the shipped roads/crg_example.crg, against
/// tests/data/crg/c_reference/<name>.mods.txt written by build_mods.sh. Heights
/// (uv2z, xy2z), the road's x/y (uv2xy), u/v back (xy2uv) and the reference line's
/// heading (uv2pk) agree to MODS_TOL; where C gives NaN (NaNs the modifiers keep) this
/// reader fills, so those points are counted, not compared. A file C refuses is refused.
/// To re-bless: rerun tests/data/crg/c_reference/build_mods.sh (see README.txt there).
#[test]
fn matches_the_c_library_with_modifiers_applied() {
    let refs = data("c_reference");
    let mut names: Vec<String> = std::fs::read_dir(&refs)
        .unwrap()
        .filter_map(|e| {
            e.ok()?
                .file_name()
                .to_str()?
                .strip_suffix(".mods.txt")
                .map(String::from)
        })
        .collect();
    names.sort();
    assert!(names.len() >= 28, "{names:?}");
    println!(
        "{:<32} {:>9} {:>9} {:>9} {:>9} {:>9} {:>6}",
        "sample", "uv2z", "uv2xy", "uv2pk", "xy2uv", "xy2z", "NaN"
    );
    let mut failures = Vec::new();
    for name in &names {
        let crg = match name.as_str() {
            "crg_example" => Path::new(env!("CARGO_MANIFEST_DIR")).join("roads/crg_example.crg"),
            n if n.starts_with("mods_") => data("crg-mods").join(format!("{n}.crg")),
            n => data("crg-txt").join(format!("{n}.crg")),
        };
        failures.extend(compare_with_modifiers(&refs, name, &crg));
    }
    assert!(
        failures.is_empty(),
        "differences above {MODS_TOL:e} (or a different verdict) against the C library \
         with modifiers: {failures:#?}"
    );
}

/// Compare `crg` (loaded with the library's modifiers) with `<refs>/<name>.mods.txt`;
/// prints a table row, returns the failure if any.
fn compare_with_modifiers(refs: &Path, name: &str, crg: &Path) -> Option<String> {
    let text = std::fs::read_to_string(refs.join(format!("{name}.mods.txt"))).unwrap();
    let c_failed = text.contains("LOAD FAILED") || text.contains("CHECK FAILED");
    let road = match CrgRoad::load(crg) {
        Ok(r) => r,
        Err(e) => {
            println!("{name:<32} refused: {e}");
            return (!c_failed).then(|| format!("{name}: refused where the C library loads it"));
        }
    };
    if c_failed {
        return Some(format!("{name}: loaded where the C library refuses it"));
    }
    let mut err = [0.0f64; 5];
    let mut nan = 0;
    let mut upd = |i: usize, got: f64, want: f64| {
        if want.is_nan() {
            nan += 1;
        } else {
            let d = (got - want).abs();
            if d.is_nan() || d > err[i] {
                err[i] = d; // a NaN from this reader sticks
            }
        }
    };
    for line in text.lines().filter(|l| l.starts_with("  u=")) {
        let f = fields(line);
        let (u, v) = (f["u"], f["v"]);
        let (x, y) = road.uv_to_xy(u, v);
        upd(1, x, f["x"]);
        upd(1, y, f["y"]);
        if f.contains_key("u2") {
            let (cx, cy) = (f["x"], f["y"]);
            let (u2, v2) = road.xy_to_uv(cx, cy);
            upd(3, u2, f["u2"]);
            upd(3, v2, f["v2"]);
            upd(4, road.height_m(cx, cy), f["z"]);
        } else {
            upd(0, road.height_uv(u, v), f["z"]);
            upd(2, road.heading_uv(u), f["phi"]);
        }
    }
    println!(
        "{name:<32} {:>9.1e} {:>9.1e} {:>9.1e} {:>9.1e} {:>9.1e} {nan:>6}",
        err[0], err[1], err[2], err[3], err[4]
    );
    err.iter()
        .any(|&e| e.is_nan() || e > MODS_TOL)
        .then(|| format!("{name}: largest differences {err:?}"))
}

/// ASAM's handmade_straight.crg lies 1.5 m to the side in its own frame: the library's
/// default modifiers put the start of its right edge (v = -1.5) at the origin.
#[test]
fn default_placement_puts_the_right_edge_start_at_the_origin() {
    let path = data("crg-txt/handmade_straight.crg");
    let placed = CrgRoad::load(&path).unwrap();
    let raw = CrgRoad::load_with(&path, CrgModifiers::None).unwrap();
    let (x, y) = placed.uv_to_xy(0.0, -1.5);
    close(x, 0.0, 1e-12);
    close(y, 0.0, 1e-12);
    close(placed.height_uv(0.0, -1.5), 0.0, 1e-12);
    let (x, y) = raw.uv_to_xy(0.0, -1.5);
    close(x, 0.0, 1e-12);
    close(y, -1.5, 1e-12);
    // The same point of the road, 1.5 m apart.
    close(
        placed.height_m(5.0, 1.5),
        raw.height_m(5.0, 0.0) - raw.height_uv(0.0, -1.5),
        1e-6,
    );
    assert!(placed.modifiers().contains(&("REFPOINT_V_FRACTION", 0.0)));
    assert!(raw.modifiers().is_empty());
    // The road file's key: "library" (default) or "none"; anything else is refused.
    use vsasim::road::Road;
    let dir = tempfile::tempdir().unwrap();
    let crg = path.display();
    let surface = |extra: &str| format!("[surface]\nkind = \"crg\"\nfile = \"{crg}\"\n{extra}\n");
    let dz = placed.height_uv(0.0, 0.0) - raw.height_uv(0.0, 0.0);
    for (extra, y, dz) in [
        ("", 1.5, dz),
        ("modifiers = \"library\"", 1.5, dz),
        ("modifiers = \"none\"", 0.0, 0.0),
    ] {
        let toml = dir.path().join("r.toml");
        std::fs::write(&toml, surface(extra)).unwrap();
        let road = vsasim::road::load_road(&toml).unwrap();
        close(road.height_m(5.0, y), raw.height_m(5.0, 0.0) + dz, 1e-9);
    }
    let toml = dir.path().join("bad.toml");
    std::fs::write(&toml, surface("modifiers = \"sideways\"")).unwrap();
    let e = vsasim::road::load_road(&toml).unwrap_err().to_string();
    assert!(
        e.contains("bad.toml") && e.contains("sideways") && e.contains("none"),
        "{e}"
    );
}

#[test]
#[ignore = "needs /tmp/opencrg_samples: the ASAM samples and C outputs, see tests/data/crg/c_reference/README.txt"]
fn matches_the_reference_c_library_on_asam_samples() {
    let dir = Path::new("/tmp/opencrg_samples");
    let refs = dir.join("c_reference");
    let Ok(entries) = std::fs::read_dir(&refs) else {
        println!("note: {} not found, nothing to compare", refs.display());
        return;
    };
    let mut names: Vec<String> = entries
        .filter_map(|e| e.ok())
        .filter_map(|e| {
            e.file_name()
                .to_str()?
                .strip_suffix(".mods0.txt")
                .map(String::from)
        })
        .collect();
    names.sort();
    println!(
        "{:<32} {:>10} {:>10} {:>10} {:>10} {:>10}",
        "sample", "uv2z", "uv2xy", "xy2uv", "xy2z", "n(NaN)"
    );
    let mut failures = Vec::new();
    for name in names {
        let text = std::fs::read_to_string(refs.join(format!("{name}.mods0.txt"))).unwrap();
        let crg = dir.join(format!("{name}.crg"));
        let road = match CrgRoad::load_with(&crg, CrgModifiers::None) {
            Ok(r) => r,
            Err(e) => {
                let c_failed = text.contains("LOAD FAILED");
                println!(
                    "{name:<32} not loaded: {e} (C library: {})",
                    if c_failed { "fails too" } else { "loads" }
                );
                // The upstream belgian_block.crg is damaged (CR LF pairs in its binary
                // data turned into LF by a 2020 commit): C reads garbage, this reader
                // refuses it; belgian_block_demo.crg is the intact earlier version.
                if !c_failed && name != "belgian_block" {
                    failures.push(name);
                }
                continue;
            }
        };
        let (mut ez, mut exy, mut euv, mut exyz, mut nan) = (0.0f64, 0.0f64, 0.0f64, 0.0f64, 0);
        for line in text.lines().filter(|l| l.starts_with("  u=")) {
            let f = fields(line);
            if f.contains_key("u2") {
                let (x, y) = (f["x"], f["y"]);
                let (u, v) = road.xy_to_uv(x, y);
                euv = euv.max((u - f["u2"]).abs()).max((v - f["v2"]).abs());
                if f["z"].is_nan() {
                    nan += 1;
                } else {
                    exyz = exyz.max((road.height_m(x, y) - f["z"]).abs());
                }
            } else {
                let (u, v) = (f["u"], f["v"]);
                let (x, y) = road.uv_to_xy(u, v);
                exy = exy.max((x - f["x"]).abs()).max((y - f["y"]).abs());
                if f["z"].is_nan() {
                    nan += 1;
                } else {
                    ez = ez.max((road.height_uv(u, v) - f["z"]).abs());
                }
            }
        }
        println!("{name:<32} {ez:>10.2e} {exy:>10.2e} {euv:>10.2e} {exyz:>10.2e} {nan:>10}");
        if ez.max(exy).max(euv).max(exyz) > 1e-6 {
            failures.push(name);
        }
    }
    // With modifiers: the binary samples' outputs of build_mods.sh (the text samples are
    // compared in CI by matches_the_c_library_with_modifiers_applied).
    for name in ["belgian_block_demo"] {
        if refs.join(format!("{name}.mods.txt")).is_file() {
            failures.extend(compare_with_modifiers(
                &refs,
                name,
                &dir.join(format!("{name}.crg")),
            ));
        }
    }
    assert!(
        failures.is_empty(),
        "differences above 1e-6 (1e-9 with modifiers) in {failures:?}"
    );
}

// ---------------------------------------------------------------------------------------
// Hand-made samples with hand-computed heights.

/// straight.crg: u = 0..4 by 1 m along +x from (10, 5), v = -1, 0, 1 (y = 5 + v),
/// START_Z = 1, grid (rows u, columns v = -1, 0, 1):
///   u0: 0    0    0
///   u1: 0.1  0.2  0.3
///   u2: 0.2  NaN  0.4     NaN → nearest valid along v; a tie (both 1 m) → the right one, 0.2
///   u3: 0   -0.1  0
///   u4: 0.05 0.05 0.05
#[test]
fn straight_ascii_road_heights_by_hand() {
    let r = load("straight.crg");
    assert_eq!(r.nu(), 5);
    assert_eq!(r.v_positions(), &[-1.0, 0.0, 1.0]);
    assert_eq!(r.nan_count(), 1);
    let t = 1e-7; // the grid is stored as f32
    // On grid nodes: START_Z + z.
    close(r.height_m(11.0, 6.0), 1.0 + 0.3, t); // u 1, v 1
    close(r.height_m(13.0, 5.0), 1.0 - 0.1, t); // u 3, v 0 (touching field -0.1000000)
    close(r.height_m(12.0, 5.0), 1.0 + 0.2, t); // u 2, v 0: the NaN, filled with 0.2
    // Between nodes, bilinear: u 0.5, v -0.5: mean of 0, 0, 0.1, 0.2 = 0.075.
    close(r.height_m(10.5, 4.5), 1.075, t);
    // u 1.25, v 0.5: at u1 (0.2 + 0.3)/2 = 0.25, at u2 (0.2 + 0.4)/2 = 0.3,
    // 0.25 + 0.25·(0.3 − 0.25) = 0.2625.
    close(r.height_m(11.25, 5.5), 1.2625, t);
    // Beyond the ends (keep the last cross section) and the sides (keep the last long
    // section): u −3 → row u0 = 0; u 7 → row u4 = 0.05; v 2.5 at u 1 → v 1 = 0.3.
    close(r.height_m(7.0, 5.0), 1.0, t);
    close(r.height_m(17.0, 5.3), 1.05, t);
    close(r.height_m(11.0, 7.5), 1.3, t);
    close(r.height_m(20.0, -3.0), 1.05, t); // beyond both
    // The road coordinates themselves.
    let (u, v) = r.xy_to_uv(12.3, 4.2);
    close(u, 2.3, 1e-12);
    close(v, -0.8, 1e-12);
    // Non-finite queries never give NaN.
    assert!(r.height_m(f64::NAN, 0.0).is_finite());
    assert!(r.height_m(f64::INFINITY, 1e308).is_finite());
    assert!(r.height_m(1e300, -1e300).is_finite());
}

/// curved.crg: heading 0 for the segments up to u = 3 m, then π/2 (1.5707963): points
/// (0,0) (1,0) (2,0) (3,0) (3,1) (3,2) (3,3); long sections at v = −1, 0, 0.5, 1 (listed
/// out of order); z = 0.01·u_i + g(v), g = 0, 0.02, 0.05, 0.
#[test]
fn curved_road_follows_its_reference_line() {
    let r = load("curved.crg");
    assert_eq!(r.v_positions(), &[-1.0, 0.0, 0.5, 1.0]);
    let pts: Vec<(f64, f64)> = r.reference_line().collect();
    let want = [
        (0., 0.),
        (1., 0.),
        (2., 0.),
        (3., 0.),
        (3., 1.),
        (3., 2.),
        (3., 3.),
    ];
    for (p, w) in pts.iter().zip(want) {
        close(p.0, w.0, 1e-6);
        close(p.1, w.1, 1e-6);
    }
    // END_PHI is not in the file: the last phi (the file's 7-digit value, not π/2).
    #[allow(clippy::approx_constant)]
    let last_phi = 1.5707963;
    close(r.heading_range().1, last_phi, 1e-12);
    let t = 1e-6;
    // East leg, (1.5, 0.25): segment P1→P2, v = 0.25, u = 1.5 (ta = tb = 0.5);
    // z = 0.015 + g(0.25) = 0.015 + (0.02 + 0.5·0.03) = 0.05.
    let (u, v) = r.xy_to_uv(1.5, 0.25);
    close(u, 1.5, t);
    close(v, 0.25, t);
    close(r.height_m(1.5, 0.25), 0.05, t);
    // North leg, (2.5, 1.5): heading north, west is left: v = +0.5, u = 3 + 1.5;
    // z = 0.045 + g(0.5) = 0.095.
    let (u, v) = r.xy_to_uv(2.5, 1.5);
    close(u, 4.5, t);
    close(v, 0.5, t);
    close(r.height_m(2.5, 1.5), 0.095, t);
    // Right of the north leg (x > 3): (3.75, 2.0) → u 5, v −0.75;
    // z = 0.05 + g(−0.75) = 0.05 + 0.25·0.02 = 0.055.
    close(r.height_m(3.75, 2.0), 0.055, t);
    // Past the end along the end heading: (3, 5) → u = 6 + 2 = 8, v 0 → keep row u6:
    // 0.06 + 0.02.
    let (u, v) = r.xy_to_uv(3.0, 5.0);
    close(u, 8.0, t);
    close(v, 0.0, t);
    close(r.height_m(3.0, 5.0), 0.08, t);
    // Before the start: (−2, 0.5) → u −2, v 0.5 → row u0: g(0.5) = 0.05.
    close(r.height_m(-2.0, 0.5), 0.05, t);
    // uv → xy inverts it on the legs.
    let (x, y) = r.uv_to_xy(4.5, 0.5);
    close(x, 2.5, t);
    close(y, 1.5, t);
}

/// sloped_banked.crg (LDFI): heading atan2(3, 4) (cos 0.8, sin 0.6), u = 0..6 by 2 m,
/// v = −2, 0, 2; START_Z 10; slope per segment 0.01, 0.02, −0.01 (row 0's 9.0 is
/// ignored): z_ref = 10, 10.02, 10.06, 10.04; banking 0, 0.01, 0.02, 0.02; grid zero
/// except 0.1 at (u 2, v 2).
#[test]
fn slope_and_banking_add_to_the_grid() {
    let r = load("sloped_banked.crg");
    let xy = |u: f64, v: f64| (0.8 * u - 0.6 * v, 0.6 * u + 0.8 * v);
    let h = |u, v| {
        let (x, y) = xy(u, v);
        r.height_m(x, y)
    };
    let t = 1e-8; // the grid is stored as f32 (0.1 → 0.100000001490116)
    // Node u 2, v 2: 0.1 + z_ref 10.02 + banking 0.01·2.
    close(h(2.0, 2.0), 10.14, t);
    // u 3, v 1: grid (0 + 0 + 0.1 + 0)/4 = 0.025, z_ref (10.02 + 10.06)/2 = 10.04,
    // banking (0.01 + 0.02)/2 · 1 = 0.015 → 10.08.
    close(h(3.0, 1.0), 10.08, t);
    // u 3, v 5 (beyond the left edge): grid keeps v 2: (0.1 + 0)/2 = 0.05; banking uses
    // v clamped to 2: 0.015·2 = 0.03 → 10.04 + 0.05 + 0.03 = 10.12.
    close(h(3.0, 5.0), 10.12, t);
    // u 10 (beyond the end): row u 6: z_ref 10.04, banking 0.02·(−1) → 10.02.
    close(h(10.0, -1.0), 10.02, t);
    // u −1 before the start: row u0: z_ref 10, banking 0 → 10.
    close(h(-1.0, 1.0), 10.0, t);
}

/// binary_krbi.crg / binary_kdbi.crg (make_samples.py): from (100, −50) heading 0.25
/// rad, u = 0..2.5 by 0.5, v = −1, 0, 1; z(i, k) = 0.001·i·(k+1) except NaN (odd
/// payloads) at (i 2, k 2) and (i 4, k 0), filled from k 1: 0.004 and 0.008.
#[test]
fn binary_samples_krbi_and_kdbi() {
    for (name, z0, tol) in [
        ("binary_krbi.crg", 0.0, 1e-7),
        ("binary_kdbi.crg", 0.5, 1e-7),
    ] {
        let r = load(name);
        assert_eq!(r.nu(), 6, "{name}: trailing NaN records are padding");
        assert_eq!(r.nan_count(), 2, "{name}");
        let (c, s) = (0.25f64.cos(), 0.25f64.sin());
        let h = |u: f64, v: f64| r.height_m(100.0 + u * c - v * s, -50.0 + u * s + v * c);
        // u 1.0 (row 2), v 0.5: between 0.004 and the filled 0.004.
        close(h(1.0, 0.5), z0 + 0.004, tol);
        // u 1.25, v −0.5: mean of 0.002, 0.004, 0.003, 0.006 = 0.00375.
        close(h(1.25, -0.5), z0 + 0.00375, tol);
        // Node (row 4, v −1), a NaN: filled with row 4, v 0 = 0.008.
        close(h(2.0, -1.0), z0 + 0.008, tol);
        // Beyond the end: row 5, v 0: 0.010.
        close(h(4.0, 0.0), z0 + 0.010, tol);
    }
}

// ---------------------------------------------------------------------------------------
// Options, modifiers

fn text(name: &str) -> String {
    std::fs::read_to_string(data(name)).unwrap()
}

fn parse(name: &str, s: &str) -> Result<CrgRoad, String> {
    CrgRoad::parse_with(s.as_bytes(), Path::new(name), CrgModifiers::None)
        .map_err(|e| e.to_string())
}

fn with_block(base: &str, block: &str) -> String {
    base.replacen("$KD_Definition", &format!("{block}\n$\n$KD_Definition"), 1)
}

#[test]
fn border_options_are_honoured() {
    let base = text("straight.crg");
    let s = with_block(
        &base,
        "$ROAD_CRG_OPTS\n BORDER_MODE_U = 1  ! zero\n BORDER_OFFSET_U = 0.5\n \
         BORDER_MODE_V = 2\n BORDER_OFFSET_V = 0.25\n REFLINE_SEARCH_FAR = 1.5\n CHECK_EPS = 1e-6",
    );
    let r = parse("opts.crg", &s).unwrap();
    // Beyond the end in u with mode 1: exactly the u offset.
    close(r.height_m(17.0, 5.0), 0.5, 1e-12);
    // Beyond the side with mode 2: the kept value (1 + 0.3) + the v offset.
    close(r.height_m(11.0, 7.5), 1.55, 1e-7);
    // Inside: unchanged.
    close(r.height_m(11.0, 6.0), 1.3, 1e-7);
}

/// refs/straight_ref.crg names ../straight.crg on two lines, replaces its options with
/// border mode u = 1 (offset 0.5) and overrides START_Z with 2: the straight road's hand
/// values (see above) + 1 inside, exactly 0.5 beyond the end.
#[test]
fn file_references_load_the_named_file_under_the_including_blocks() {
    let r = load("refs/straight_ref.crg");
    assert!(r.path().ends_with("straight.crg"), "{}", r.path().display());
    close(r.height_m(11.0, 6.0), 2.3, 1e-7);
    close(r.height_m(12.0, 5.0), 2.2, 1e-7);
    close(r.height_m(17.0, 5.0), 0.5, 1e-12);
    // A chain of references is followed; a missing target and a cycle are errors.
    let dir = std::env::temp_dir().join(format!("vsasim_crg_refs_{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let straight = data("straight.crg");
    std::fs::write(
        dir.join("a.crg"),
        format!("$ROAD_CRG_FILE\n{}\n$\n", straight.display()),
    )
    .unwrap();
    std::fs::write(dir.join("b.crg"), "$ROAD_CRG_FILE\n a.crg\n$\n").unwrap();
    let r = CrgRoad::load_with(&dir.join("b.crg"), CrgModifiers::None).unwrap();
    close(r.height_m(11.0, 6.0), 1.3, 1e-7);
    std::fs::write(dir.join("c.crg"), "$ROAD_CRG_FILE\n c.crg\n$\n").unwrap();
    let e = CrgRoad::load(&dir.join("c.crg")).unwrap_err().to_string();
    assert!(e.contains("c.crg") && e.contains("nested"), "{e}");
    std::fs::write(dir.join("d.crg"), "$ROAD_CRG_FILE\n nowhere.crg\n$\n").unwrap();
    let e = CrgRoad::load(&dir.join("d.crg")).unwrap_err().to_string();
    assert!(
        e.contains("d.crg") && e.contains("line 1") && e.contains("nowhere.crg"),
        "{e}"
    );
    std::fs::write(
        dir.join("e.crg"),
        "$ROAD_CRG_FILE\n $VSASIM_NO_SUCH_VAR/x.crg\n$\n",
    )
    .unwrap();
    let e = CrgRoad::load(&dir.join("e.crg")).unwrap_err().to_string();
    assert!(
        e.contains("environment variable `VSASIM_NO_SUCH_VAR` is not set"),
        "{e}"
    );
    std::fs::remove_dir_all(&dir).ok();
}

/// Issue 25: a `$ROAD_CRG_FILE` name starting with `$NAME` (an environment variable, as
/// some CRG tools write them). The C library ends the block at a `$` in the first column
/// (`tagIsEndOfSection`) and replaces `$NAME` by the variable's value elsewhere
/// (`decodeIncludeFile`): an indented name loads the file the variable leads to, one in
/// the first column is refused with the file, the line, the name and why (it was reported
/// as an "unknown block").
#[test]
fn an_include_name_starting_with_an_environment_variable_is_expanded_as_the_c_library_does() {
    let d = tempfile::tempdir().unwrap();
    let write = |name: &str, body: &str| {
        std::fs::write(d.path().join(name), body).unwrap();
        std::fs::write(
            d.path().join(format!("{name}.toml")),
            format!(
                "name = \"r\"\n[surface]\nkind = \"crg\"\nfile = \"{name}\"\nmodifiers = \"none\"\n"
            ),
        )
        .unwrap();
    };
    write(
        "indented.crg",
        "$ROAD_CRG_FILE\n $VSASIM_TEST_CRG_DIR/straight.crg ! through the variable\n$\n",
    );
    write(
        "first_column.crg",
        "$ROAD_CRG_FILE\n$VSASIM_TEST_CRG_DIR/straight.crg\n$\n",
    );
    write(
        "direct.crg",
        &format!("$ROAD_CRG_FILE\n {}\n$\n", data("straight.crg").display()),
    );
    let road = |name: &str| {
        let out = d.path().join(format!("out_{name}"));
        let o = std::process::Command::new(env!("CARGO_BIN_EXE_vsasim"))
            .args([
                "road",
                d.path().join(format!("{name}.toml")).to_str().unwrap(),
                "--length-m",
                "20",
                "--out",
                out.to_str().unwrap(),
            ])
            .env("VSASIM_TEST_CRG_DIR", data(""))
            .output()
            .unwrap();
        (o, out.join("road.csv"))
    };
    let (o, via) = road("indented.crg");
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    // The same road as straight.crg named by its path.
    let (o, direct) = road("direct.crg");
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let (via, direct) = (
        std::fs::read_to_string(via).unwrap(),
        std::fs::read_to_string(direct).unwrap(),
    );
    assert!(via.lines().count() > 10 && via == direct);
    let (o, _) = road("first_column.crg");
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success() && !e.contains("panicked"), "{e}");
    assert!(
        e.contains("first_column.crg")
            && e.contains("line 2 $ROAD_CRG_FILE")
            && e.contains("$VSASIM_TEST_CRG_DIR/straight.crg")
            && e.contains("environment variable")
            && e.contains("indent the line"),
        "{e}"
    );
}

#[test]
fn modifiers_are_applied_unless_none() {
    let base = text("straight.crg");
    // Values as the C library reads them (atoi: "2.000000000+e00" is 2, as in ASAM's
    // handmade_platform.crg).
    let s = with_block(
        &base,
        "$ROAD_CRG_MODS\ngrid_nan_mode = 2.000000000+e00\nREFPOINT_X = 100",
    );
    let r = parse("mods.crg", &s).unwrap();
    assert!(r.modifiers().is_empty());
    close(r.height_m(11.0, 6.0), 1.3, 1e-7); // the file's own frame
    let r = CrgRoad::parse(s.as_bytes(), Path::new("mods.crg")).unwrap();
    // REFPOINT_X = 100: the start of the right edge (u 0, v -1; z = START_Z + 0) goes to
    // (100, 0, 0): x + 90, y - 4, z - 1.
    close(r.height_m(101.0, 2.0), 0.3, 1e-7);
    let (x, y) = r.uv_to_xy(0.0, -1.0);
    close(x, 100.0, 1e-12);
    close(y, 0.0, 1e-12);
    // An offset move, scaled heights, and the errors the C library's check raises.
    let s = with_block(
        &base,
        "$ROAD_CRG_MODS\nREFLINE_OFFSET_Z = 0.5\nSCALE_Z_GRID = 2 ! twice",
    );
    let r = CrgRoad::parse(s.as_bytes(), Path::new("mods.crg")).unwrap();
    close(r.height_m(11.0, 6.0), 1.0 + 0.6 + 0.5, 1e-7);
    for (block, want) in [
        ("REFPOINT_X = 1\nREFLINE_OFFSET_X = 1", "REFLINE_OFFSET_X"),
        ("GRID_NAN_OFFSET = 0.1", "GRID_NAN_OFFSET"),
        ("GRID_NAN_MODE = 7", "grid_nan_mode is 0"),
        ("SCALE_LENGTH = -1", "SCALE_LENGTH"),
        ("REFPOINT_U = 1\nREFPOINT_U_FRACTION = 0.5", "only one"),
        ("REFPOINT_Y = north", "not a number"),
        ("REFPOINT_Y = 1\nREFPOINT_Y = 2", "twice"),
    ] {
        let s = with_block(&base, &format!("$ROAD_CRG_MODS\n{block}"));
        let e = CrgRoad::parse(s.as_bytes(), Path::new("bad_mods.crg"))
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("bad_mods.crg") && e.contains(want),
            "{block}: {e}"
        );
    }
}

// ---------------------------------------------------------------------------------------
// Malformed input: an error naming the file and the place, never a panic.

#[track_caller]
fn rejects(name: &str, s: &str, wants: &[&str]) {
    let e = parse(name, s)
        .err()
        .unwrap_or_else(|| panic!("{name} was accepted"));
    assert!(
        e.contains(name),
        "{name}: error does not name the file: {e}"
    );
    for w in wants {
        assert!(e.contains(w), "{name}: error lacks `{w}`: {e}");
    }
}

#[test]
fn malformed_ascii_files_are_rejected_with_their_place() {
    let st = text("straight.crg");
    let cu = text("curved.crg");
    // Truncated data: the last data line (line 31) missing → END_U disagrees; a short
    // line → a missing value.
    let lines: Vec<&str> = st.lines().collect();
    let n = lines.len();
    rejects(
        "trunc.crg",
        &lines[..n - 1].join("\n"),
        &["REFERENCE_LINE_END_U", "5 cross sections", "hold 4"],
    );
    let short = st.replace(" 0.0500000 0.0500000 0.0500000", " 0.0500000 0.0500000");
    rejects(
        "short.crg",
        &short,
        &[&format!("line {n}"), "value 3", "missing"],
    );
    // Wrapped rows cut in the middle: curved has 5 channels, one line per row; make a
    // two-line-per-row LDFI file lose its last line.
    let sb = text("sloped_banked.crg");
    let sb_lines: Vec<&str> = sb.lines().collect();
    rejects(
        "wrap.crg",
        &sb_lines[..sb_lines.len() - 1].join("\n"),
        &["truncated", "record"],
    );
    // Too many values on a line.
    rejects(
        "long.crg",
        &st.replace(
            " 0.1000000 0.2000000 0.3000000",
            " 0.1000000 0.2000000 0.3000000 0.4000000",
        ),
        &["more than 3 values"],
    );
    // Non-number in the data.
    rejects(
        "junk.crg",
        &st.replace(" 0.2000000 0.3000000", " 0.2000000 0.3x00000"),
        &["0.3x00000", "not a number", "column 21"],
    );
    // NaN in the reference line (phi of row 3).
    rejects(
        "phi_nan.crg",
        &cu.replace(" 0.0000000 0.0800000", " *missing* 0.0800000"),
        &["reference line phi", "cross section 3", "line 27"],
    );
    // Unknown `$` block.
    rejects(
        "block.crg",
        &with_block(&st, "$ROAD_CRG_EXTRA\nFOO = 1"),
        &["$ROAD_CRG_EXTRA", "unknown block"],
    );
    rejects(
        "include.crg",
        &with_block(&st, "$ROAD_CRG_FILE\nother.crg"),
        &["$ROAD_CRG_FILE", "header blocks only"],
    );
    // Unknown channel name, bad unit.
    rejects(
        "chan.crg",
        &st.replace("D:long section 2,m", "D:long sektion 2,m"),
        &["long sektion 2", "unknown channel", "line 22"],
    );
    rejects(
        "unit.crg",
        &cu.replace("D:reference line phi,rad", "D:reference line phi,deg"),
        &["\"deg\"", "`rad`"],
    );
    rejects(
        "unit2.crg",
        &st.replace("D:long section 2,m", "D:long section 2,mm"),
        &["\"mm\"", "`m`"],
    );
    rejects(
        "xy.crg",
        &st.replace("D:long section 2,m", "D:reference line x,m"),
        &["reference line x", "not supported"],
    );
    // Numbering gaps, duplicates and mixtures of long sections.
    rejects(
        "gap.crg",
        &st.replace("D:long section 2,m", "D:long section 4,m"),
        &["1..3"],
    );
    rejects(
        "mix.crg",
        &st.replace("D:long section 2,m", "D:long section at v = 0.0,m"),
        &["mixes"],
    );
    rejects(
        "dupv.crg",
        &cu.replace("at v = 1.0,m", "at v = 0.5,m"),
        &["closer than 1e-6"],
    );
    // Non-numbers and unknown keys in the header.
    rejects(
        "num.crg",
        &st.replace(
            "REFERENCE_LINE_INCREMENT = 1.0",
            "REFERENCE_LINE_INCREMENT = one",
        ),
        &[
            "line 9",
            "REFERENCE_LINE_INCREMENT",
            "\"one\"",
            "not a finite number",
        ],
    );
    rejects(
        "key.crg",
        &st.replace("REFERENCE_LINE_START_X", "REFERENCE_LINE_BEGIN_X"),
        &["REFERENCE_LINE_BEGIN_X", "unknown $ROAD_CRG key"],
    );
    rejects(
        "inc.crg",
        &st.replace(
            "REFERENCE_LINE_INCREMENT = 1.0",
            "REFERENCE_LINE_INCREMENT = 0",
        ),
        &["REFERENCE_LINE_INCREMENT", "1e-6"],
    );
    rejects(
        "eq.crg",
        &st.replace(
            "REFERENCE_LINE_START_Y   = 5.0",
            "REFERENCE_LINE_START_Y   5.0",
        ),
        &["line 11", "KEY = value"],
    );
    // Unsupported options name their key.
    for (k, v) in [
        ("BORDER_MODE_U", "3"),
        ("BORDER_MODE_V", "0"),
        ("REFLINE_CONTINUATION", "1"),
        ("BORDER_SMOOTH_UBEG", "2.0"),
    ] {
        rejects(
            "opt.crg",
            &with_block(&st, &format!("$ROAD_CRG_OPTS\n{k} = {v}")),
            &[k, "not supported"],
        );
    }
    rejects(
        "opt.crg",
        &with_block(&st, "$ROAD_CRG_OPTS\nBORDER_MODE_U = 7"),
        &["BORDER_MODE_U", "0, 1, 2, 3 or 4"],
    );
    rejects(
        "opt.crg",
        &with_block(&st, "$ROAD_CRG_OPTS\nBORDER_FOO = 1"),
        &["BORDER_FOO", "unknown"],
    );
    rejects(
        "mod.crg",
        &with_block(&st, "$ROAD_CRG_MODS\nSCALE_FOO = 1"),
        &["SCALE_FOO", "unknown"],
    );
    // Data format, structure.
    rejects("fmt.crg", &st.replace("#:LRFI", "#:LRBI"), &["#:LRBI"]);
    rejects(
        "nodata.crg",
        st.split("$$$$$$$$10").next().unwrap(),
        &["no data section"],
    );
    rejects("empty.crg", "", &["no data section"]);
    rejects(
        "stray.crg",
        &format!("hello\n{st}"),
        &["line 1", "outside any block"],
    );
    rejects(
        "one.crg",
        &st.replace("D:long section 2,m\n", "")
            .replace("D:long section 3,m", "D:long section 2,m"),
        &["line 2"],
    );
    rejects(
        "norows.crg",
        &format!("{}$$$$$$$$\n", st.split("$$$$$$$$10").next().unwrap()),
        &["0 cross section"],
    );
}

fn binary_with_end_u(end_u: &str) -> Vec<u8> {
    let b = std::fs::read(data("binary_kdbi.crg")).unwrap();
    let at = b.windows(8).position(|w| w == b"$$$$$$$$").unwrap();
    let head = String::from_utf8(b[..at].to_vec()).unwrap().replace(
        "REFERENCE_LINE_END_U     = 2.5",
        &format!("REFERENCE_LINE_END_U = {end_u}"),
    );
    [head.as_bytes(), &b[at..]].concat()
}

#[test]
fn malformed_binary_files_are_rejected_with_their_place() {
    let ok = std::fs::read(data("binary_kdbi.crg")).unwrap();
    let p = |b: &[u8], n: &str| {
        CrgRoad::parse(b, Path::new(n))
            .map(|_| ())
            .map_err(|e| e.to_string())
    };
    p(&ok, "ok.crg").unwrap();
    // Truncated: END_U says 6 records of 32 bytes.
    let e = p(&ok[..ok.len() - 10], "cut.crg").unwrap_err();
    assert!(
        e.contains("cut.crg") && e.contains("truncated") && e.contains("byte"),
        "{e}"
    );
    // More records than bytes; a grid beyond 2e8 values is refused before reading.
    let e = p(&binary_with_end_u("3.0"), "more.crg").unwrap_err();
    assert!(e.contains("truncated"), "{e}");
    let e = p(&binary_with_end_u("1e9"), "huge.crg").unwrap_err();
    assert!(
        e.contains("REFERENCE_LINE_END_U") && e.contains("200000000"),
        "{e}"
    );
    // NaN in the reference line: phi of row 3 (bytes 3·32 after the data start).
    let start = ok.len() - 6 * 32;
    let mut bad = ok.clone();
    bad[start + 3 * 32..start + 3 * 32 + 8].copy_from_slice(&f64::NAN.to_be_bytes());
    let e = p(&bad, "phi.crg").unwrap_err();
    assert!(
        e.contains(&format!("byte {}", start + 96)) && e.contains("reference line phi"),
        "{e}"
    );
    // Infinity in the grid.
    let mut bad = ok.clone();
    bad[start + 8..start + 16].copy_from_slice(&f64::INFINITY.to_be_bytes());
    let e = p(&bad, "inf.crg").unwrap_err();
    assert!(
        e.contains(&format!("byte {}", start + 8)) && e.contains("finite"),
        "{e}"
    );
    // All NaN.
    let mut bad = ok.clone();
    for r in 0..6 {
        for c in 1..4 {
            let o = start + r * 32 + c * 8;
            bad[o..o + 8].copy_from_slice(&f64::NAN.to_be_bytes());
        }
    }
    let e = p(&bad, "allnan.crg").unwrap_err();
    assert!(e.contains("every grid value is NaN"), "{e}");
}

/// Random byte edits of every sample: errors or roads, never a panic, never a NaN height.
#[test]
fn mutated_files_never_panic() {
    let mut seed = 0x9e37_79b9_7f4a_7c15u64;
    let mut next = move || {
        seed ^= seed << 13;
        seed ^= seed >> 7;
        seed ^= seed << 17;
        seed
    };
    let junk = b"0123456789.-+eE*$!=,:D \n\r\x00\xff";
    for name in [
        "straight.crg",
        "curved.crg",
        "sloped_banked.crg",
        "binary_krbi.crg",
        "binary_kdbi.crg",
    ] {
        let base = std::fs::read(data(name)).unwrap();
        for _ in 0..1500 {
            let mut b = base.clone();
            for _ in 0..(1 + next() % 4) {
                let i = (next() % b.len() as u64) as usize;
                match next() % 3 {
                    0 => b[i] = junk[(next() % junk.len() as u64) as usize],
                    1 => {
                        b.remove(i);
                    }
                    _ => b.truncate(i),
                }
                if b.is_empty() {
                    break;
                }
            }
            if let Ok(r) = CrgRoad::parse(&b, Path::new(name)) {
                for (x, y) in [
                    (0.0, 0.0),
                    (11.0, 6.0),
                    (101.0, -49.0),
                    (-1e3, 1e3),
                    (2.0, 1.5),
                ] {
                    assert!(r.height_m(x, y).is_finite(), "{name}: NaN at ({x}, {y})");
                }
            }
        }
    }
}

// ---------------------------------------------------------------------------------------
// Through the road TOML and the CLI, and the shipped example.

#[test]
fn crg_road_through_the_cli() {
    let dir = tempfile::tempdir().unwrap();
    let points = dir.path().join("points.csv");
    std::fs::write(&points, "x_m,y_m\n11.0,6.0\n10.5,4.5\n17.0,5.0\n12.0,5.0\n").unwrap();
    let out = dir.path().join("out");
    let args: Vec<std::ffi::OsString> = vec![
        "vsasim".into(),
        "road".into(),
        data("straight_road.toml").into(),
        "--points".into(),
        points.into(),
        "--out".into(),
        out.clone().into(),
    ];
    vsasim::cli::run_args(args).unwrap();
    let csv = std::fs::read_to_string(out.join("heights.csv")).unwrap();
    let z: Vec<f64> = csv
        .lines()
        .skip(1)
        .map(|l| l.split(',').nth(2).unwrap().parse().unwrap())
        .collect();
    // As in straight_ascii_road_heights_by_hand (START_Z 1): node, bilinear, beyond the
    // end, the filled NaN.
    let want = [1.3, 1.075, 1.05, 1.2];
    assert_eq!(z.len(), want.len(), "{csv}");
    for (g, w) in z.iter().zip(want) {
        close(*g, w, 1e-7);
    }
}

#[test]
fn shipped_example_road_loads() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("roads/crg_example.toml");
    let road = vsasim::road::load_road(&path).unwrap();
    use vsasim::road::Road;
    let crg = CrgRoad::load(&path.with_extension("crg")).unwrap();
    assert_eq!(crg.nu(), 401);
    close(crg.u_range().1, 200.0, 1e-9);
    // Heights of a few cm everywhere on the road, the 4 cm table on top at u 105.
    let mut max: f64 = 0.0;
    for i in 0..=400 {
        let (x, y) = crg.uv_to_xy(i as f64 * 0.5, 0.7);
        let z = road.height_m(x, y);
        close(z, crg.height_uv(i as f64 * 0.5, 0.7), 1e-6);
        max = max.max(z.abs());
    }
    assert!(max > 0.02 && max < 0.08, "{max}");
}

/// Query cost (printed; run with --nocapture): straight road and the gently curved
/// shipped example, points along and across the road.
#[test]
fn query_cost() {
    // A 200 m road sampled every 1 cm (20 001 cross sections) turning gently left.
    let mut fine = String::from(
        "$ROAD_CRG\nREFERENCE_LINE_INCREMENT = 0.01\nLONG_SECTION_V_RIGHT = -2\n\
         LONG_SECTION_V_INCREMENT = 2\n$\n$KD_Definition\n#:LRFI\n\
         D:reference line phi,rad\nD:long section 1,m\nD:long section 2,m\n\
         D:long section 3,m\n$\n$$$$\n",
    );
    for i in 0..20_001 {
        let phi = 0.0 * (i as f64 * 0.01); // curvature 0.002 1/m
        let z = 0.01 * (i as f64 * 0.037).sin();
        fine += &format!("{phi:10.7}{z:10.7}{z:10.7}{z:10.7}\n");
    }
    let roads = [
        ("straight.crg", load("straight.crg")),
        (
            "crg_example.crg",
            CrgRoad::load(&Path::new(env!("CARGO_MANIFEST_DIR")).join("roads/crg_example.crg"))
                .unwrap(),
        ),
        (
            "200 m at 1 cm",
            CrgRoad::parse(fine.as_bytes(), Path::new("fine.crg")).unwrap(),
        ),
    ];
    for (name, r) in &roads {
        let (u0, u1) = r.u_range();
        let (v0, v1) = r.v_range();
        let pts: Vec<(f64, f64)> = (0..10_000)
            .map(|i| {
                let f = i as f64 / 10_000.0;
                r.uv_to_xy(
                    u0 + f * (u1 - u0),
                    v0 + ((i * 37) % 100) as f64 / 100.0 * (v1 - v0),
                )
            })
            .collect();
        let t = std::time::Instant::now();
        let mut s = 0.0;
        let reps = 50;
        for _ in 0..reps {
            for &(x, y) in &pts {
                s += r.height_m(x, y);
            }
        }
        let ns = t.elapsed().as_nanos() as f64 / (reps * pts.len()) as f64;
        println!("{name}: {ns:.0} ns per height_m query (checksum {s:.3})");
        assert!(s.is_finite());
    }
}
