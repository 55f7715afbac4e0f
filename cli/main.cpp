#include "cli/registry.h"

int main(int argc, char** argv) { return ledvae::run_cli(argc, argv); }
