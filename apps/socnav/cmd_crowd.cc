#include "apps/socnav/commands.h"
namespace socnav::cli { void AddCrowdCommand(CLI::App&, Runner*) {} }
