#include "apps/socnav/commands.h"
namespace socnav::cli { void AddPlanCommand(CLI::App&, Runner*) {} }
