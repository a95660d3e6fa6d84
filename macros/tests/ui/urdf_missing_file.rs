// A URDF that does not exist: the error points at its path.
dtilde_macros::kernels!(urdf = "tests/ui/urdf/no_such_robot.urdf");

fn main() {}
