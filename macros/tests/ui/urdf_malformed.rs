// A URDF that is not XML: the error points at its path and names the problem. (The path climbs
// from trybuild's project, target/tests/trybuild/dtilde-macros/, to this directory.)
dtilde_macros::kernels!(urdf = "../../../../macros/tests/ui/urdf/malformed.urdf");

fn main() {}
