//! modelDescription.xml and the generated table agree, and the code's physics defaults are
//! the description's start values.

use fmi_schema::fmi2::{Causality, Fmi2ModelDescription, ScalarVariableElement, Variability};
use gearmesh::interface::variables::{self, VARIABLES, VarKind};

fn description() -> Fmi2ModelDescription {
    let text = include_str!("../modelDescription/modelDescription.xml");
    text.parse().expect("fmi-schema parses the description")
}

#[test]
fn xml_and_generated_table_agree() {
    let md = description();
    let xml: Vec<_> = md.get_model_variables().collect();
    assert_eq!(xml.len(), VARIABLES.len());
    for (x, v) in xml.iter().zip(VARIABLES) {
        assert_eq!(x.name, v.name);
        assert_eq!(x.value_reference, v.vr, "{}", v.name);
        let causality = match v.causality {
            variables::Causality::Parameter => Causality::Parameter,
            variables::Causality::CalculatedParameter => Causality::CalculatedParameter,
            variables::Causality::Input => Causality::Input,
            variables::Causality::Output => Causality::Output,
            variables::Causality::Local => Causality::Local,
        };
        assert_eq!(x.causality, causality, "{}", v.name);
        let variability = match v.variability {
            variables::Variability::Constant => Variability::Constant,
            variables::Variability::Fixed => Variability::Fixed,
            variables::Variability::Tunable => Variability::Tunable,
            variables::Variability::Discrete => Variability::Discrete,
            variables::Variability::Continuous => Variability::Continuous,
        };
        assert_eq!(x.variability.unwrap_or_default(), variability, "{}", v.name);
        match (&x.elem, v.kind) {
            (ScalarVariableElement::Real(r), VarKind::Real) => assert_eq!(r.start, v.start),
            (ScalarVariableElement::Integer(i), VarKind::Integer) => {
                assert_eq!(i.start.map(f64::from), v.start)
            }
            (ScalarVariableElement::Boolean(b), VarKind::Boolean) => {
                assert_eq!(b.start.map(|s| if s { 1.0 } else { 0.0 }), v.start)
            }
            (ScalarVariableElement::Enumeration, VarKind::Enumeration) => {}
            (e, k) => panic!("{}: XML type {e:?} vs table {k:?}", v.name),
        }
        if let (Some(lo), Some(s)) = (v.min, v.start) {
            assert!(s >= lo, "{}: start below min", v.name);
        }
        if let (Some(hi), Some(s)) = (v.max, v.start) {
            assert!(s <= hi, "{}: start above max", v.name);
        }
    }
}

#[test]
fn guid_is_derived_from_the_content() {
    let g = variables::GUID;
    assert_eq!(g.len(), 38);
    assert!(g.starts_with('{') && g.ends_with('}'));
    assert_eq!(description().guid, "@GUID@");
}

#[test]
fn interface_names_of_the_design_exist() {
    for name in [
        "T1",
        "T2",
        "phi1",
        "phi2",
        "w1",
        "w2",
        "dsigma",
        "F_mesh",
        "V_Sigma",
        "V_Sigma_max",
        "n_contact",
        "z1",
        "z2",
        "m_n",
        "alpha_n",
        "x1",
        "x2",
        "b",
        "E",
        "nu",
        "J1",
        "J2",
        "C_a1",
        "C_a2",
        "stiffness_model",
        "zeta",
        "w1_start",
        "eps_alpha",
        "p_b",
        "r_b1",
        "r_b2",
        "c_single_max",
        "c_gamma",
        "m_red",
        "omega_s",
        "n_E1",
    ] {
        assert!(variables::by_name(name).is_some(), "{name} missing");
    }
}

/// An attribute of the type element of variable `name`, read from its line of the source.
fn type_attribute(name: &str, attr: &str) -> Option<String> {
    let text = include_str!("../modelDescription/modelDescription.xml");
    let line = text
        .lines()
        .find(|l| l.contains(&format!("<ScalarVariable name=\"{name}\"")))?;
    let key = format!(" {attr}=\"");
    let at = line.find(&key)? + key.len();
    Some(line[at..].split('"').next()?.to_string())
}

/// The refusal (if any) of the start values with parameter `name` set to `v`.
fn refusal(name: &str, v: f64) -> Option<gearmesh::physics::params::ParamError> {
    use gearmesh::interface::params::params_from_values;
    let mut values = variables::Values::start();
    values.set(variables::by_name(name).unwrap(), v);
    params_from_values(&values)
        .and_then(|p| p.validate().map(|_| ()))
        .err()
}

/// Declared ranges and enforced ranges are the same, both ways: every Real and Integer
/// parameter declares min and max, equal to the range the validation enforces, with the same
/// display unit; each declared bound passes the own-range check (a refusal there can only be
/// a combination, stated as such), and the value just outside is refused, naming the
/// parameter, its value and the declared range in display units.
#[test]
fn declared_ranges_are_the_enforced_ranges() {
    use gearmesh::physics::ranges::{RANGES, range, show};
    let mut declared = 0;
    for v in VARIABLES {
        if v.causality != variables::Causality::Parameter
            || !matches!(v.kind, VarKind::Real | VarKind::Integer)
        {
            continue;
        }
        declared += 1;
        let r = range(v.name).unwrap_or_else(|| panic!("{} has no enforced range", v.name));
        assert_eq!(v.min, Some(r.lo), "{}: declared min", v.name);
        assert_eq!(v.max, Some(r.hi), "{}: declared max", v.name);
        assert_eq!(r.integer, v.kind == VarKind::Integer, "{}", v.name);
        let unit = type_attribute(v.name, "displayUnit")
            .or_else(|| type_attribute(v.name, "unit"))
            .unwrap_or_default();
        assert_eq!(unit, r.unit, "{}: display unit", v.name);
        for bound in [r.lo, r.hi] {
            if let Some(e) = refusal(v.name, bound) {
                assert!(
                    !e.valid.contains("declared range"),
                    "{} = {bound} (declared bound) refused by its range: {e}",
                    v.name
                );
            }
        }
        let step = |x: f64| {
            if r.integer {
                1.0
            } else {
                (x.abs() * 1e-6).max(1e-12)
            }
        };
        for outside in [
            r.lo - step(r.lo),
            r.hi + step(r.hi),
            f64::NAN,
            f64::INFINITY,
        ] {
            if r.integer && !outside.is_finite() {
                continue;
            }
            let e = refusal(v.name, outside)
                .unwrap_or_else(|| panic!("{} = {outside} accepted", v.name));
            assert_eq!(e.parameter, v.name, "{e}");
            let msg = e.to_string();
            assert!(
                msg.starts_with(&format!(
                    "parameter {} = {} is invalid",
                    v.name,
                    show(v.name, outside)
                )),
                "{msg}"
            );
            assert!(msg.contains("(its declared range)"), "{msg}");
            let (lo, hi) = (show(v.name, r.lo), show(v.name, r.hi));
            let lo_num = lo.split(' ').next().unwrap();
            assert!(msg.contains(&format!("{lo_num} to {hi}")), "{msg}");
        }
    }
    assert_eq!(declared, RANGES.len(), "every enforced range is declared");
}

/// Enumeration parameters accept exactly their declared items.
#[test]
fn enumerations_accept_their_items_only() {
    for v in VARIABLES {
        if v.kind != VarKind::Enumeration || v.causality != variables::Causality::Parameter {
            continue;
        }
        let lo = v.items.iter().map(|i| i.1).min().unwrap();
        let hi = v.items.iter().map(|i| i.1).max().unwrap();
        for (_, item) in v.items {
            let e = refusal(v.name, *item as f64);
            assert!(e.as_ref().is_none_or(|e| e.parameter != v.name), "{e:?}");
        }
        for bad in [lo - 1, hi + 1] {
            let e = refusal(v.name, bad as f64).expect("refused");
            assert_eq!(e.parameter, v.name);
        }
    }
}
