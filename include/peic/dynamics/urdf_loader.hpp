// Builds a RigidBodyChain from a URDF file (parsed with urdfdom).
//
// The chain is the sequence of movable joints from the root link to the tip.
// Links attached by fixed joints are merged into the moving body they hang
// from (mass, COM and inertia combined; placements of joints below them
// composed). Supported joint types: revolute, continuous, prismatic.
//
// Errors are peic::FileError naming the file and the problem: file missing,
// malformed XML / invalid URDF, non-serial tree, a moving link without mass or
// with a non-positive-definite inertia, unsupported joint types.
#pragma once

#include <string>

#include "peic/dynamics/rigid_body.hpp"

namespace peic {

/// Loads the URDF at path. The chain's source() is path.
RigidBodyChain load_urdf_chain(const std::string& path);

/// Same from URDF text; source_name is used in error messages and as source().
RigidBodyChain parse_urdf_chain(const std::string& urdf_xml, const std::string& source_name);

}  // namespace peic
