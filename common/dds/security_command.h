#pragma once
// `navrl security init`: the CA, governance, identities and permissions of dds/security.h.

#include "cli/app.h"

namespace navrl::dds {

void register_security_commands(cli::CommandRegistry& registry);

}  // namespace navrl::dds
