// Sphere-contact colouring (World::colorSphereContacts): a particle touching many
// smaller ones (the 60-700 mm PSD has boulders among pebbles) needs a colour
// per contact. Up to World's 256 colours they are swept in batches; only
// contacts beyond them go to the serial list, and either way the result is
// the same for any thread count.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <set>

#include "berm_sim/core/world.h"

namespace berm_sim {
namespace {

struct Hub {
  std::uint32_t contacts = 0, colors = 0, serial = 0;
  std::uint32_t boulder_colors = 0;  // distinct colours among the boulder's coloured contacts
  std::uint32_t boulder_colored = 0;  // the boulder's contacts within the colours
  std::uint64_t hash = 0;
};

/// A boulder of radius 1 m with n pebbles of 0.05 m pressed onto it
/// (Fibonacci points, 1 mm overlap), no gravity, one step.
Hub hub(int n, int threads) {
  World::Settings s;
  s.threads = threads;
  s.gravity = Vec3::Zero();
  World w(s);
  const auto rock = w.materials().addMaterial("rock");
  ContactMaterial m;
  m.friction = 0.5;
  m.rolling = 0.2;
  w.materials().setPair(rock, rock, m);
  Particles& p = w.particles();
  p.add(Vec3::Zero(), 1.0, 2600.0, rock, Vec3::Zero());
  const double golden = M_PI * (3.0 - std::sqrt(5.0));
  for (int i = 0; i < n; ++i) {
    const double z = 1.0 - (2.0 * i + 1.0) / n, r = std::sqrt(1.0 - z * z);
    const Vec3 dir(r * std::cos(golden * i), r * std::sin(golden * i), z);
    // Pebbles moving inwards, so every contact takes an impulse.
    p.add((1.05 - 1e-3) * dir, 0.05, 2600.0, rock, -0.1 * dir);
  }
  w.step();
  Hub h;
  h.contacts = w.stats().solve.sphere_contacts;
  h.colors = w.stats().solve.colors;
  h.serial = w.stats().solve.serial_sphere_contacts;
  h.hash = w.stateHash();
  // Contacts of one colour share no movable particle: every coloured
  // contact of the boulder (particle 0) has a colour of its own.
  std::set<std::uint16_t> seen;
  for (const SphereContact& c : w.sphereContacts()) {
    if ((c.a != 0 && c.b != 0) || c.color >= 256) continue;
    ++h.boulder_colored;
    seen.insert(c.color);
  }
  h.boulder_colors = static_cast<std::uint32_t>(seen.size());
  return h;
}

TEST(Coloring, ABoulderWith200ContactsIsSweptInBatches) {
  // 200 pebbles on the boulder (not touching each other): at least 200
  // colours, all within the 256, nothing left to the serial list (64
  // colours, as before, left over 136 contacts to it).
  const Hub one = hub(200, 1), two = hub(200, 2);
  EXPECT_GE(one.contacts, 200u);
  EXPECT_GE(one.colors, 200u);
  EXPECT_LE(one.colors, 256u);
  EXPECT_EQ(one.serial, 0u);
  EXPECT_EQ(one.boulder_colored, 200u);
  EXPECT_EQ(one.boulder_colors, one.boulder_colored) << "two contacts of the boulder share a colour";
  EXPECT_EQ(one.hash, two.hash) << "1 and 2 threads differ";
  std::printf("coloring: 200 pebbles: %u contacts, %u colours, %u serial\n", one.contacts, one.colors, one.serial);
}

TEST(Coloring, ContactsBeyondTheColoursAreSolvedSeriallyAlike) {
  // 300 pebbles: 256 colours, the rest of the boulder's contacts serial; the
  // same state on 1 and 2 threads.
  const Hub one = hub(300, 1), two = hub(300, 2);
  EXPECT_GE(one.contacts, 300u);
  EXPECT_EQ(one.colors, 256u);
  EXPECT_GE(one.serial, 300u - 256u);
  EXPECT_EQ(one.boulder_colors, one.boulder_colored) << "two contacts of the boulder share a colour";
  EXPECT_EQ(one.hash, two.hash) << "1 and 2 threads differ";
  std::printf("coloring: 300 pebbles: %u contacts, %u colours, %u serial\n", one.contacts, one.colors, one.serial);
}

}  // namespace
}  // namespace berm_sim
