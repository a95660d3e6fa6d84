// A URDF whose links `arm-1` and `arm_1` become one identifier: the error names both.
dtilde_macros::kernels!(urdf = "../../../../macros/tests/ui/urdf/colliding_names.urdf");

fn main() {}
