// A URDF with a mimic joint: the error points at its path and names the joint.
dtilde_macros::kernels!(urdf = "../../../../macros/tests/ui/urdf/mimic.urdf");

fn main() {}
