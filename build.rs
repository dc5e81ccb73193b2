//! GearMesh's build script: the variable table from modelDescription/modelDescription.xml
//! and the linker version script exports.map (both through the shell's build-time half,
//! crate `fmi2_build`).

fn main() {
    fmi2_build::build_model("modelDescription/modelDescription.xml");
}
