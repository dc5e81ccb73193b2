//! The build-time half of the FMI 2.0 shell (crate `fmi2_shell`): reads a model's
//! modelDescription.xml, the one list of its FMU variables, checks it and generates the
//! variable table the shell uses (`$OUT_DIR/variables.rs`: `GUID`, `VARIABLES`, `idx`,
//! `slot`). Called from the build.rs of each model crate through [`build_model`].
//!
//! fmi-schema parses the description as every importer built on it will; roxmltree supplies
//! the attributes fmi-schema does not keep (min/max, Enumeration start). The ModelStructure is
//! checked against the variable list, so a forgotten output fails the build with the fix.

use fmi_schema::fmi2::{
    Causality, Fmi2ModelDescription, Initial, ScalarVariableElement, Variability,
};
use sha2::{Digest, Sha256};
use std::fmt::Write as _;
use std::path::Path;

/// GUID = the first 128 bits of SHA-256 of the description text (with its "@GUID@"
/// placeholder), written as a UUID. package.py derives the same value.
pub fn guid(text: &str) -> String {
    let h = Sha256::digest(text.as_bytes());
    let x: String = h.iter().take(16).map(|b| format!("{b:02x}")).collect();
    format!(
        "{{{}-{}-{}-{}-{}}}",
        &x[0..8],
        &x[8..12],
        &x[12..16],
        &x[16..20],
        &x[20..32]
    )
}

/// The whole build script of a model crate: its variable table from the model description
/// at `source` ([`generate`]) and the linker version script `exports.map` of the crate's
/// directory, which keeps the FMU binary's exports to the FMI functions (on ELF targets:
/// Windows takes them from the linker's .def file, macOS has no version scripts).
pub fn build_model(source: &str) {
    println!("cargo:rerun-if-changed=build.rs");
    let dir = std::env::var("CARGO_MANIFEST_DIR").expect("run from a build script");
    let map = Path::new(&dir).join("exports.map");
    println!("cargo:rerun-if-changed={}", map.display());
    // A version script is an ELF notion: on Windows the export list is the linker's .def
    // file, cut to the FMI functions by package.py's linker wrapper, and Apple's ld has no
    // such option (docs/PLATFORMS.md).
    let windows = std::env::var("CARGO_CFG_TARGET_OS").as_deref() == Ok("windows");
    let apple = std::env::var("CARGO_CFG_TARGET_VENDOR").as_deref() == Ok("apple");
    if !windows && !apple {
        println!(
            "cargo:rustc-cdylib-link-arg=-Wl,--version-script={}",
            map.display()
        );
    }
    generate(source);
}

/// Generates `$OUT_DIR/variables.rs` from the model description at `source` (a path
/// relative to the model crate's directory, with the GUID placeholder `@GUID@`); panics with
/// the fix when the description is inconsistent. The generated code uses the shell's
/// `VarInfo`, `VarKind`, `Causality` and `Variability`, which must be in scope where it is
/// included.
pub fn generate(source: &str) {
    println!("cargo:rerun-if-changed={source}");
    let text = std::fs::read_to_string(source).expect("read modelDescription.xml");
    let md: Fmi2ModelDescription = text.parse().unwrap_or_else(|e| {
        panic!("{source}: fmi-schema cannot parse it: {e:?}");
    });
    assert_eq!(
        md.guid, "@GUID@",
        "{source}: guid must be the placeholder @GUID@"
    );
    let doc = roxmltree::Document::parse(&text).expect("xml");
    let sv_nodes: Vec<_> = doc
        .descendants()
        .filter(|n| n.has_tag_name("ScalarVariable"))
        .collect();
    let vars: Vec<_> = md.get_model_variables().collect();
    // Enumeration items by type name (fmi-schema does not keep them).
    let mut enum_items = std::collections::HashMap::new();
    for st in doc.descendants().filter(|n| n.has_tag_name("SimpleType")) {
        let items: Vec<String> = st
            .descendants()
            .filter(|n| n.has_tag_name("Item"))
            .map(|it| {
                format!(
                    "({:?}, {})",
                    it.attribute("name").unwrap(),
                    it.attribute("value").unwrap()
                )
            })
            .collect();
        enum_items.insert(st.attribute("name").unwrap().to_string(), items.join(", "));
    }
    assert_eq!(sv_nodes.len(), vars.len());

    let mut out = String::new();
    writeln!(
        out,
        "/// GUID of this model description (SHA-256 of its source)."
    )
    .unwrap();
    writeln!(out, "pub const GUID: &str = {:?};", guid(&text)).unwrap();
    writeln!(out, "/// The variable table, in ModelVariables order.").unwrap();
    writeln!(out, "pub const VARIABLES: &[VarInfo] = &[").unwrap();
    let mut consts = String::new();
    let mut slots = String::new();
    let mut n_inputs = 0;
    let mut seen = std::collections::HashSet::new();
    let mut expect_outputs = Vec::new();
    let mut expect_initial = Vec::new();
    for (i, (v, node)) in vars.iter().zip(&sv_nodes).enumerate() {
        let elem = node.first_element_child().expect("type element");
        let attr = |a: &str| elem.attribute(a).map(|s| s.parse::<f64>().expect(a));
        let (kind, start) = match &v.elem {
            ScalarVariableElement::Real(r) => ("Real", r.start),
            ScalarVariableElement::Integer(x) => ("Integer", x.start.map(|s| s as f64)),
            ScalarVariableElement::Boolean(x) => {
                ("Boolean", x.start.map(|s| if s { 1.0 } else { 0.0 }))
            }
            ScalarVariableElement::Enumeration => ("Enumeration", attr("start")),
            ScalarVariableElement::String => {
                panic!("{}: String variables are not supported", v.name)
            }
        };
        assert!(
            // FMI 2.0: Real, Integer/Enumeration and Boolean have separate reference spaces.
            seen.insert((kind.replace("Enumeration", "Integer"), v.value_reference)),
            "{}: duplicate value reference {}",
            v.name,
            v.value_reference
        );
        let causality = match v.causality {
            Causality::Parameter => "Parameter",
            Causality::CalculatedParameter => "CalculatedParameter",
            Causality::Input => "Input",
            Causality::Output => "Output",
            Causality::Local => "Local",
            Causality::Independent => panic!("no independent variable is exported"),
        };
        let variability = v.variability.unwrap_or_default();
        let variability_s = match variability {
            Variability::Constant => "Constant",
            Variability::Fixed => "Fixed",
            Variability::Tunable => "Tunable",
            Variability::Discrete => "Discrete",
            Variability::Continuous => "Continuous",
        };
        let initial_calc = matches!(v.initial, Some(Initial::Calculated) | Some(Initial::Approx));
        match v.causality {
            Causality::Parameter | Causality::Input => {
                assert!(
                    start.is_some(),
                    "{}: a parameter or input needs a start value",
                    v.name
                )
            }
            Causality::Output => {
                expect_outputs.push(i as u32 + 1);
                if initial_calc {
                    expect_initial.push(i as u32 + 1);
                }
            }
            Causality::CalculatedParameter => expect_initial.push(i as u32 + 1),
            _ => {}
        }
        let items = if kind == "Enumeration" {
            let t = elem
                .attribute("declaredType")
                .expect("Enumeration needs declaredType");
            enum_items
                .get(t)
                .unwrap_or_else(|| panic!("{}: unknown type {t}", v.name))
                .clone()
        } else {
            String::new()
        };
        let opt = |x: Option<f64>| match x {
            Some(x) => format!("Some({x:?})"),
            None => "None".into(),
        };
        writeln!(
            out,
            "    VarInfo {{ name: {:?}, vr: {}, kind: VarKind::{kind}, causality: Causality::{causality}, variability: Variability::{variability_s}, start: {}, min: {}, max: {}, items: &[{items}] }},",
            v.name,
            v.value_reference,
            opt(start),
            opt(attr("min")),
            opt(attr("max"))
        )
        .unwrap();
        writeln!(consts, "    /// Index of `{}` in VARIABLES.", v.name).unwrap();
        writeln!(consts, "    pub const {}: usize = {i};", v.name).unwrap();
        if causality == "Input" {
            writeln!(
                slots,
                "    /// Slot of input `{}` among the inputs.",
                v.name
            )
            .unwrap();
            writeln!(slots, "    pub const {}: usize = {n_inputs};", v.name).unwrap();
            n_inputs += 1;
        }
    }
    writeln!(out, "];").unwrap();
    writeln!(out, "/// Indices into VARIABLES by variable name.").unwrap();
    writeln!(
        out,
        "#[allow(non_upper_case_globals)]\npub mod idx {{\n{consts}}}"
    )
    .unwrap();
    writeln!(
        out,
        "/// Slots of the inputs (their order in the table): the index of an input's slope and\n\
         /// set time in the shell's input ramps."
    )
    .unwrap();
    writeln!(
        out,
        "#[allow(non_upper_case_globals, dead_code)]\npub mod slot {{\n{slots}}}"
    )
    .unwrap();

    let indices = |unknowns: &[fmi_schema::fmi2::Fmi2VariableDependency]| -> Vec<u32> {
        unknowns.iter().map(|u| u.index).collect()
    };
    let outputs = indices(&md.model_structure.outputs.unknowns);
    let initial = indices(&md.model_structure.initial_unknowns.unknowns);
    let show = |v: &[u32]| {
        v.iter()
            .map(|i| format!("      <Unknown index=\"{i}\"/>"))
            .collect::<Vec<_>>()
            .join("\n")
    };
    assert_eq!(
        outputs,
        expect_outputs,
        "{source}: ModelStructure/Outputs must list every output by index:\n{}",
        show(&expect_outputs)
    );
    assert_eq!(
        initial,
        expect_initial,
        "{source}: ModelStructure/InitialUnknowns must list these indices:\n{}",
        show(&expect_initial)
    );
    let dest = Path::new(&std::env::var("OUT_DIR").unwrap()).join("variables.rs");
    std::fs::write(dest, out).unwrap();
}
