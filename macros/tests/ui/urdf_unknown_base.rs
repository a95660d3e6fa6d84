// An unknown base for a URDF: the error points at it.
dtilde_macros::kernels!(
    urdf = "../../../../macros/tests/ui/urdf/two_links.urdf",
    base = "wheeled"
);

fn main() {}
