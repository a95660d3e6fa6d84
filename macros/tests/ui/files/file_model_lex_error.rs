// A model file that the lexer cannot read (a bracket left open): the message is the lexer's, at
// its line and column in the file, whatever the line and indent of this invocation.
    dtilde_macros::kernels!(file = "../../../../macros/tests/ui/files/models/unclosed.dtl");

fn main() {}
