//! The shaders without a GPU: they parse and validate with naga, their structs have the
//! layout of the Rust twins, their functions have Rust twins of the same name, and their
//! constants come from one place.

use navfield::shaders::{ADVANCE, FIELD, RASTER, SCENE, advance_module, raster_module};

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
    for (name, source) in [("advance", advance_module()), ("raster", raster_module())] {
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
    let twins = [
        twin!(Obstacle { center, r2, a0, _pad0, a1, _pad1, a2, _pad2 }),
        twin!(World {
            center0,
            radius0_sq,
            target_pos,
            obstacle_start,
            q0,
            obstacle_count,
            q1,
            _pad0,
            q2,
            _pad1
        }),
        twin!(Job { k, eta, eps, tol, max_steps, kind, outer_barrier, stall }),
        twin!(StopRange { start, count }),
        twin!(FieldSample { direction, log_norm, log_phi, free, _pad0, _pad1 }),
        twin!(AdvanceParams { count, steps, row_width, _pad0 }),
        twin!(AgentState { pos, steps, anchor, quiet_windows, world, job, outcome, obstacle }),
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
    let mut found = 0;
    for source in [advance_module(), raster_module()] {
        let module = validated(&source);
        for (_, ty) in module.types.iter() {
            let (Some(name), naga::TypeInner::Struct { members, span }) = (&ty.name, &ty.inner) else {
                continue;
            };
            let Some((_, size, fields)) = twins.iter().find(|t| t.0 == name) else { continue };
            assert_eq!(*span as usize, *size, "size of {name}");
            let wgsl: Vec<(String, usize)> =
                members.iter().map(|m| (m.name.clone().unwrap(), m.offset as usize)).collect();
            let rust: Vec<(String, usize)> = fields.iter().map(|(f, o)| (f.to_string(), *o)).collect();
            assert_eq!(wgsl, rust, "members of {name}");
            found += 1;
        }
    }
    // Shared structs appear in both modules.
    assert!(found >= twins.len(), "only {found} structs compared");
}

#[test]
fn every_field_function_has_a_rust_twin_of_the_same_name() {
    let rust = [include_str!("../../src/field.rs"), include_str!("../../src/flow.rs")].concat();
    let mut names = Vec::new();
    for line in FIELD.lines() {
        if let Some(rest) = line.strip_prefix("fn ") {
            let name = rest.split('(').next().unwrap();
            assert!(
                rust.contains(&format!("fn {name}(")) || rust.contains(&format!("fn {name}<")),
                "shaders/field.wgsl fn {name} has no twin in src/field.rs or src/flow.rs"
            );
            names.push(name.to_string());
        }
    }
    assert!(names.len() >= 12, "{names:?}");
}

#[test]
fn shader_constants_have_one_source() {
    for (name, source) in [("field", FIELD), ("scene", SCENE), ("advance", ADVANCE), ("raster", RASTER)] {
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
