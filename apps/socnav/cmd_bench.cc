#include "apps/socnav/commands.h"
namespace socnav::cli { void AddBenchCommands(CLI::App&, Runner*) {} }
