//! The shaders without a GPU: they parse and validate with naga, their structs have the
//! layout of the Rust twins, their functions have Rust twins of the same name, and their
//! constants come from one place.

use navfield::shaders::{
    ADVANCE, DIM2, DIM3, Dimension, FIELD, RASTER, SCENE, advance_module, raster_module,
};

fn validated(source: &str) -> naga::Module {
    let module =
        naga::front::wgsl::parse_str(source).unwrap_or_else(|e| panic!("{}", e.emit_to_string(source)));
    naga::valid::Validator::new(naga::valid::ValidationFlags::all(), naga::valid::Capabilities::default())
        .validate(&module)
        .unwrap_or_else(|e| panic!("{}", e.emit_to_string(source)));
    module
}

#[test]
fn every_shader_module_parses_and_validates() {
    let modules = [
        ("advance", advance_module(Dimension::Two)),
        ("advance", advance_module(Dimension::Three)),
        ("raster", raster_module()),
    ];
    for (name, source) in modules {
        let module = validated(&source);
        let entries: Vec<&str> = module.entry_points.iter().map(|e| e.name.as_str()).collect();
        match name {
            "advance" => assert_eq!(entries, ["advance"]),
            _ => assert_eq!(entries, ["raster", "sample"]),
        }
        for e in &module.entry_points {
            assert_eq!(e.workgroup_size, [navfield::consts::WORKGROUP_SIZE, 1, 1]);
        }
    }
}

#[cfg(feature = "gpu")]
#[test]
fn wgsl_structs_have_the_layout_of_their_rust_twins() {
    use navfield::engine::gpu::layout::*;
    use std::mem::{offset_of, size_of};
    macro_rules! twin {
        ($t:ident { $($f:ident),* $(,)? }) => {
            (stringify!($t), size_of::<$t>(), vec![$((stringify!($f), offset_of!($t, $f))),*])
        };
    }
    let shared = vec![
        twin!(Job { k, eta, eps, tol, max_steps, kind, outer_barrier, stall }),
        twin!(StopRange { start, count }),
        twin!(AdvanceParams { count, steps, row_width, _pad0 }),
    ];
    // Each dimension file's records under their WGSL names, with the shared ones.
    let mut three = vec![
        twin!(Sym3 { r0, _pad0, r1, _pad1, r2, _pad2 }),
        twin!(Obstacle3 { center, r2, a }),
        twin!(World3 { center0, radius0_sq, q, obstacle_start, obstacle_count, _pad0, _pad1 }),
        twin!(AgentState3 { pos, steps, anchor, quiet_windows, world, job, outcome, obstacle }),
        twin!(FieldSample { direction, log_norm, log_phi, free, _pad0, _pad1 }),
        twin!(RasterParams {
            origin,
            width,
            u_min,
            u_max,
            v_min,
            v_max,
            height,
            axis_u,
            axis_v,
            count,
            row_width,
            world,
            first,
            _pad0
        }),
    ];
    three.extend(shared.clone());
    let mut two = vec![
        twin!(Sym2 { xx, xy, yy }),
        twin!(Obstacle2 { center, a, r2 }),
        twin!(World2 { center0, q, radius0_sq, obstacle_start, obstacle_count }),
        twin!(AgentState2 { pos, anchor, steps, quiet_windows, world, job, outcome, obstacle }),
    ];
    two.extend(shared);
    let modules = [
        (advance_module(Dimension::Two), &two, 6),
        (advance_module(Dimension::Three), &three, 7),
        (raster_module(), &three, 6),
    ];
    for (source, twins, expected) in modules {
        let module = validated(&source);
        let mut found = 0;
        for (_, ty) in module.types.iter() {
            let (Some(name), naga::TypeInner::Struct { members, span }) = (&ty.name, &ty.inner) else {
                continue;
            };
            // The Rust twin of a dimension's record carries the dimension in its name.
            let Some((_, size, fields)) =
                twins.iter().find(|t| t.0 == name || t.0.strip_suffix(['2', '3']) == Some(name.as_str()))
            else {
                continue;
            };
            assert_eq!(*span as usize, *size, "size of {name}");
            let wgsl: Vec<(String, usize)> =
                members.iter().map(|m| (m.name.clone().unwrap(), m.offset as usize)).collect();
            let rust: Vec<(String, usize)> = fields.iter().map(|(f, o)| (f.to_string(), *o)).collect();
            assert_eq!(wgsl, rust, "members of {name}");
            found += 1;
        }
        assert!(found >= expected, "only {found} structs compared");
    }
}

#[test]
fn every_field_function_has_a_rust_twin_of_the_same_name() {
    let rust = [include_str!("../../src/field.rs"), include_str!("../../src/flow.rs")].concat();
    let mut names = Vec::new();
    for line in [FIELD, DIM2, DIM3].iter().flat_map(|s| s.lines()) {
        if let Some(rest) = line.strip_prefix("fn ") {
            let name = rest.split('(').next().unwrap();
            assert!(
                rust.contains(&format!("fn {name}(")) || rust.contains(&format!("fn {name}<")),
                "shaders/ fn {name} has no twin in src/field.rs or src/flow.rs"
            );
            names.push(name.to_string());
        }
    }
    assert!(names.len() >= 12, "{names:?}");
}

#[test]
fn shader_constants_have_one_source() {
    let sources = [
        ("field", FIELD),
        ("dim2", DIM2),
        ("dim3", DIM3),
        ("scene", SCENE),
        ("advance", ADVANCE),
        ("raster", RASTER),
    ];
    for (name, source) in sources {
        assert!(
            !source.lines().any(|l| l.trim_start().starts_with("const ")),
            "shaders/{name}.wgsl declares its own constants; they belong in src/consts.rs"
        );
    }
    let prelude = navfield::consts::wgsl_prelude();
    assert!(
        prelude.contains(&format!("const OUTCOME_STALLED: u32 = {}u;", navfield::consts::OUTCOME_STALLED))
    );
    assert!(prelude.contains(&format!("const STALL_WINDOW: u32 = {}u;", navfield::consts::STALL_WINDOW)));
    // The f32 twins of the f64 constants of `1/P`.
    assert!(prelude.contains(&format!("const PAIR_EXP: i32 = {}i;", navfield::consts::PAIR_EXP_F32)));
    assert!(prelude.contains(&format!("const PAIR_GROUP: u32 = {}u;", navfield::consts::PAIR_GROUP_F32)));
    assert!(
        prelude.contains(&format!("const EXPONENT_CLAMP: i32 = {}i;", navfield::consts::EXPONENT_CLAMP_F32))
    );
}

/// The GPU backend builds its modules without naga's forced loop bounding, which is sound
/// only when no loop can run forever: every loop must count a `u32` up by one to a bound.
#[test]
fn every_shader_loop_counts_up_to_a_bound() {
    let mut loops = 0;
    for source in [FIELD, DIM2, DIM3, SCENE, ADVANCE, RASTER] {
        for line in source.lines().map(str::trim_start).filter(|l| !l.starts_with("//")) {
            let words: Vec<&str> = line.split(|c: char| !(c.is_alphanumeric() || c == '_')).collect();
            assert!(!words.contains(&"loop") && !words.contains(&"while"), "an uncounted loop: {line}");
            if let Some(rest) = line.strip_prefix("for (") {
                let var = rest.strip_prefix("var ").and_then(|r| r.split(' ').next()).unwrap_or("");
                assert!(
                    !var.is_empty()
                        && rest.starts_with(&format!("var {var} = 0u; {var} < "))
                        && rest.contains(&format!("; {var}++) {{")),
                    "a loop that does not count up to a bound: {line}"
                );
                loops += 1;
            }
        }
    }
    assert!(loops >= 5, "only {loops} loops found");
}
