// nonholo-serve: the executable of `nonholo serve` (the only one that links the HTTP stack).
#include "server/cli/commands.h"

int main(int argc, char** argv) { return nonholo::RunServeCommand(argc, argv); }
