//! The shaders without a GPU: they parse and validate with naga, their structs have the
//! layout of the Rust twins, their functions have Rust twins of the same name, and their
//! constants come from one place.

use navfield::shaders::{
    ADVANCE, DIM2, DIM3, Dimension, F32, F64, FIELD, JACOBIAN, ObstacleBinding, Precision, RASTER, SCENE,
    advance_module, raster_module,
};

/// The module parsed and validated with the capabilities the backend requests for it:
/// none for f32, f64 and 64-bit integers for f64 (src/engine/gpu).
fn validated(source: &str, precision: Precision) -> naga::Module {
    use naga::valid::Capabilities;
    let module =
        naga::front::wgsl::parse_str(source).unwrap_or_else(|e| panic!("{}", e.emit_to_string(source)));
    let caps = match precision {
        Precision::F32 => Capabilities::default(),
        Precision::F64 => Capabilities::default() | Capabilities::FLOAT64 | Capabilities::SHADER_INT64,
    };
    naga::valid::Validator::new(naga::valid::ValidationFlags::all(), caps)
        .validate(&module)
        .unwrap_or_else(|e| panic!("{}", e.emit_to_string(source)));
    module
}

#[test]
fn every_shader_module_parses_and_validates() {
    let mut modules = vec![("raster", raster_module(), Precision::F32)];
    // The uniform binding validates only where the records meet the uniform layout rules.
    for p in Precision::ALL {
        for b in [ObstacleBinding::Storage, ObstacleBinding::Uniform(256)] {
            modules.extend(Dimension::ALL.map(|d| ("advance", advance_module(d, p, b), p)));
        }
    }
    for (name, source, precision) in modules {
        let module = validated(&source, precision);
        let entries: Vec<&str> = module.entry_points.iter().map(|e| e.name.as_str()).collect();
        match name {
            "advance" => assert_eq!(entries, ["advance"]),
            _ => assert_eq!(entries, ["raster", "sample"]),
        }
        for e in &module.entry_points {
            assert_eq!(e.workgroup_size, [navfield::shaders::WORKGROUP_SIZE, 1, 1]);
        }
    }
}

#[cfg(feature = "gpu")]
#[test]
fn wgsl_structs_have_the_layout_of_their_rust_twins() {
    use bytemuck::Zeroable;
    use navfield::engine::gpu::layout::*;
    use std::mem::{offset_of, size_of, size_of_val};
    // Name, size, members' offsets, and the members' sizes added up: equal to the size when
    // the record has no padding bytes, which its Pod impl relies on.
    macro_rules! twin {
        ($name:literal, $t:ty { $($f:ident),* $(,)? }) => {{
            let z = <$t>::zeroed();
            let members = 0 $(+ size_of_val(&z.$f))*;
            ($name, size_of::<$t>(), vec![$((stringify!($f), offset_of!($t, $f))),*], members)
        }};
    }
    macro_rules! records {
        ($r:ty) => {{
            let shared = vec![
                twin!("Job", Job<$r> { k, eta, eps, tol, max_steps, kind, outer_barrier, stall }),
                twin!("StopRange", StopRange { start, count }),
                twin!("AdvanceParams", AdvanceParams { count, steps, row_width, _pad0 }),
            ];
            let mut three = vec![
                twin!("Sym", Sym3<$r> { r0, _pad0, r1, _pad1, r2, _pad2 }),
                twin!("Obstacle", Obstacle3<$r> { center, r2, a }),
                twin!("World", World3<$r> { center0, radius0_sq, q, obstacle_start, obstacle_count, _pad }),
                twin!("AgentState", AgentState3<$r> {
                    pos, _pad0, anchor, _pad1, steps, quiet_windows, world, job, outcome, obstacle, _pad2, _pad3
                }),
            ];
            three.extend(shared.clone());
            let mut two = vec![
                twin!("Sym", Sym2<$r> { xx, xy, yy, _pad }),
                twin!("Obstacle", Obstacle2<$r> { center, r2, _pad0, a }),
                twin!("World", World2<$r> {
                    center0, q, radius0_sq, _pad0, obstacle_start, obstacle_count, _pad1, _pad2
                }),
                twin!("AgentState", AgentState2<$r> {
                    pos, anchor, steps, quiet_windows, world, job, outcome, obstacle, _pad0, _pad1
                }),
            ];
            two.extend(shared);
            (two, three)
        }};
    }
    let (two32, mut three32) = records!(f32);
    let (two64, three64) = records!(f64);
    let raster = vec![
        twin!("FieldSample", FieldSample { direction, log_norm, log_phi, free, _pad0, _pad1 }),
        twin!(
            "RasterParams",
            RasterParams {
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
            }
        ),
    ];
    let advance32 = three32.clone();
    three32.extend(raster);
    let storage = ObstacleBinding::Storage;
    let modules = [
        (advance_module(Dimension::Two, Precision::F32, storage), Precision::F32, &two32, 7),
        (advance_module(Dimension::Three, Precision::F32, storage), Precision::F32, &advance32, 7),
        (advance_module(Dimension::Two, Precision::F64, storage), Precision::F64, &two64, 7),
        (advance_module(Dimension::Three, Precision::F64, storage), Precision::F64, &three64, 7),
        (raster_module(), Precision::F32, &three32, 8),
    ];
    for (source, precision, twins, expected) in modules {
        let module = validated(&source, precision);
        let mut found = 0;
        for (_, ty) in module.types.iter() {
            let (Some(name), naga::TypeInner::Struct { members, span }) = (&ty.name, &ty.inner) else {
                continue;
            };
            let Some((_, size, fields, member_sizes)) = twins.iter().find(|t| t.0 == name) else {
                continue;
            };
            assert_eq!(*span as usize, *size, "size of {name} ({precision})");
            assert_eq!(*member_sizes, *size, "{name} ({precision}) has padding bytes in Rust");
            let wgsl: Vec<(String, usize)> =
                members.iter().map(|m| (m.name.clone().unwrap(), m.offset as usize)).collect();
            let rust: Vec<(String, usize)> = fields.iter().map(|(f, o)| (f.to_string(), *o)).collect();
            assert_eq!(wgsl, rust, "members of {name} ({precision})");
            found += 1;
        }
        assert!(found >= expected, "only {found} structs compared");
    }
}

#[test]
fn every_field_function_has_a_rust_twin_of_the_same_name() {
    let rust =
        [include_str!("../../crates/math/src/field.rs"), include_str!("../../crates/math/src/flow.rs")]
            .concat();
    let mut names = Vec::new();
    for line in [FIELD, DIM2, DIM3, F32, F64].iter().flat_map(|s| s.lines()) {
        if let Some(rest) = line.strip_prefix("fn ") {
            let name = rest.split('(').next().unwrap();
            assert!(
                rust.contains(&format!("fn {name}(")) || rust.contains(&format!("fn {name}<")),
                "shaders/ fn {name} has no twin in crates/math/src/field.rs or flow.rs"
            );
            names.push(name.to_string());
        }
    }
    assert!(names.len() >= 12, "{names:?}");
}

/// The h-and-Jacobian kernel's functions (its entry point aside) have twins of the same name in
/// the f64 reference (`jacobian.rs`) or the SIMD lanes that mirror it term by term.
#[test]
fn every_jacobian_function_has_a_rust_twin_of_the_same_name() {
    let rust = [
        include_str!("../../crates/math/src/jacobian.rs"),
        include_str!("../../crates/engine/src/simd/jacobian.rs"),
    ]
    .concat();
    let names: Vec<&str> = JACOBIAN
        .lines()
        .filter_map(|l| l.strip_prefix("fn "))
        .map(|rest| rest.split('(').next().unwrap())
        .filter(|name| *name != "jacobian")
        .collect();
    for name in &names {
        assert!(
            rust.contains(&format!("fn {name}(")) || rust.contains(&format!("fn {name}<")),
            "shaders/jacobian.wgsl fn {name} has no twin in jacobian.rs or simd/jacobian.rs"
        );
    }
    assert!(names.len() >= 2, "{names:?}");
}

#[test]
fn shader_constants_have_one_source() {
    let sources = [
        ("field", FIELD),
        ("f32", F32),
        ("f64", F64),
        ("dim2", DIM2),
        ("dim3", DIM3),
        ("scene", SCENE),
        ("advance", ADVANCE),
        ("raster", RASTER),
        ("jacobian", JACOBIAN),
    ];
    for (name, source) in sources {
        assert!(
            !source.lines().any(|l| l.trim_start().starts_with("const ")),
            "shaders/{name}.wgsl declares its own constants; they belong in navfield_math::consts or navfield_engine::shaders"
        );
    }
    let prelude = navfield::shaders::wgsl_prelude(Precision::F32);
    assert!(
        prelude.contains(&format!("const OUTCOME_STALLED: u32 = {}u;", navfield::consts::OUTCOME_STALLED))
    );
    assert!(prelude.contains(&format!("const STALL_WINDOW: u32 = {}u;", navfield::consts::STALL_WINDOW)));
    // The f32 twins of the f64 constants of `1/P`, and in f64 the CPU path's own.
    use navfield::consts::*;
    use navfield::shaders::{EXPONENT_CLAMP_F32, PAIR_EXP_F32, PAIR_GROUP_F32, wgsl_prelude};
    for (precision, pair_exp, pair_group, clamp) in [
        (Precision::F32, PAIR_EXP_F32, PAIR_GROUP_F32, EXPONENT_CLAMP_F32),
        (Precision::F64, PAIR_EXP, PAIR_GROUP as u32, EXPONENT_CLAMP),
    ] {
        let prelude = wgsl_prelude(precision);
        assert!(prelude.contains(&format!("const PAIR_EXP: i32 = {pair_exp}i;")), "{precision}");
        assert!(prelude.contains(&format!("const PAIR_GROUP: u32 = {pair_group}u;")), "{precision}");
        assert!(prelude.contains(&format!("const EXPONENT_CLAMP: i32 = {clamp}i;")), "{precision}");
    }
}

/// The GPU backend builds its modules without naga's forced loop bounding, which is sound
/// only when no loop can run forever: every loop must count a `u32` up by one to a bound.
#[test]
fn every_shader_loop_counts_up_to_a_bound() {
    let mut loops = 0;
    for source in [FIELD, F32, F64, DIM2, DIM3, SCENE, ADVANCE, RASTER, JACOBIAN] {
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
