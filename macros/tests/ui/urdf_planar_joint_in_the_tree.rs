// A URDF with a planar joint below the root: the error points at its path and names the joint.
dtilde_macros::kernels!(urdf = "../../../../macros/tests/ui/urdf/planar_joint.urdf");

fn main() {}
