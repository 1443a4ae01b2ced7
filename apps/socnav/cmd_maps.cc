#include "apps/socnav/commands.h"
namespace socnav::cli { void AddMapsCommands(CLI::App&, Runner*) {} }
