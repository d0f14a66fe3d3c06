// Augmentation (DESIGN.md §4.5, the paper's §4.3): random per-control-point perturbations of a
// spline tree, reproducible from a seed.
//
// For every control point of every selected node, four transformations are applied in the
// paper's order, each with its own parameter drawn from a normal distribution:
//   1. displacement   (x, y) += (dx, dy), dx and dy drawn independently      [px]
//   2. radius scale   r *= k_r  (clamped at 0: a negative draw gives a zero radius)
//   3. rotation       p = c + R(theta) (p - c)                                 [degrees]
//   4. scale          p = c + k_s (p - c)
// Rotating or scaling a single point only means something about a centre. The paper's tool
// rotates / scales the selected CPs about a centre the user picks; its scripted augmentation
// selects every node but the root, so we take, by default, the centroid of the node's own
// control points (before perturbation) as the centre: a node's CPs each turn / stretch by
// their own random amount about the middle of that node's shape. Centre::Selection uses the
// centroid of all selected CPs of the channel, Centre::Image the image centre.
//
// Distributions: the paper states mean (min + max) / 2 and standard deviation max - min.
// sigma_factor scales the deviation: 1 = the paper's statement (very strong: a displacement
// deviation of 30 px), 1/6 = the range holds +-3 sigma (about 99.7% of the draws), the saner
// choice. With `clamp`, draws are clamped to [min, max].
//
// Randomness is counter-based (splitmix64 finalizer + Box-Muller), keyed by
// (seed, node, control-point position bits, transformation, component): the result depends
// on nothing else (not on threads, not on the order of the work), and control points that
// coincide within a node (shared branch end points, junctions) move together, so branches
// that met still meet after the perturbation.
//
// Coherence (our extension, off by default): with coherence_px = L > 0 each parameter is not
// drawn independently per control point but read from a smooth random field over the image,
// the same for every node of the channel: standard normal values on a grid of L px (keyed by
// seed, transformation and grid cell), interpolated with smoothstep weights and divided by the
// root of the summed squared weights, so every point still gets an exact N(0, 1) value. Control
// points closer than about L move alike (an elastic-like deformation of the splines, nested
// levels of one stroke moving together) instead of jittering apart.
#pragma once

#include <cstdint>
#include <span>
#include <vector>

#include "spt/document.hpp"

namespace spt {

struct PerturbRange {
    double min = 0.0, max = 0.0;
    double mean() const { return 0.5 * (min + max); }
    double span() const { return max - min; }
};

enum class PerturbCentre : std::uint8_t { Node = 0, Selection = 1, Image = 2 };

struct PerturbParams {
    PerturbRange displacement{-15.0, 15.0};  // px
    PerturbRange radius_scale{0.75, 1.5};
    PerturbRange rotation{-15.0, 15.0};       // degrees
    PerturbRange scale{0.75, 1.5};
    double sigma_factor = 1.0;  // sigma = sigma_factor * (max - min); 1 = the paper
    bool clamp = false;         // clamp each draw to [min, max]
    PerturbCentre centre = PerturbCentre::Node;
    double coherence_px = 0.0;  // 0 = independent draws per control point (the paper)
};

inline constexpr double kMinCoherencePx = 0.01;  // the shortest correlation length other than 0

// Throws spt::Error(kExitUsage) when a range has min > max, a value is not finite,
// sigma_factor < 0, or coherence_px is neither 0 nor >= kMinCoherencePx.
void validate(const PerturbParams& params);

// ---- Counter-based randomness (exposed for tests) ----
std::uint64_t splitmix64(std::uint64_t x);            // the splitmix64 output function of x
std::uint64_t mix_key(std::uint64_t a, std::uint64_t b);
double uniform_open01(std::uint64_t key);             // in (0, 1), 53 bits
double standard_normal(std::uint64_t key);            // Box-Muller on two derived uniforms
// N(mean, sigma) draw for a range under the params (optionally clamped).
double draw(const PerturbRange& range, const PerturbParams& params, std::uint64_t key);
// The same from a given standard normal value z.
double draw_from(const PerturbRange& range, const PerturbParams& params, double z);
// Smooth N(0, 1) field at (x, y): see "Coherence" above (cell = grid spacing in px > 0).
double normal_field(std::uint64_t key, double x, double y, double cell);

// Seed of variant `index` of an input named by `name_hash` under a user seed.
std::uint64_t variant_seed(std::uint64_t seed, std::uint64_t name_hash, std::uint64_t index);
std::uint64_t fnv1a64(const void* data, std::size_t size);

// Perturbs the control points of the nodes with selected[n] != 0 (selected.size() = node
// count; an empty span = every node but the root). image_w/h give the centre for
// PerturbCentre::Image. The draws depend on the seed, the node id and the control point's
// position, not on the channel: coincident control points of the channels of a colour image
// move alike, so colours stay aligned. Throws spt::Error(kExitData) on malformed offsets.
void perturb_splines(Splines& splines, std::size_t node_count, std::span<const std::uint8_t> selected,
                     const PerturbParams& params, std::uint64_t seed, int image_w, int image_h);

// Every channel with splines (or only the channel named `only_channel` when non-empty);
// `nodes` (ids) selects the same ids in each perturbed channel, empty = all but the root.
// Throws spt::Error(kExitUsage) for an id out of range or an unknown channel name,
// spt::Error(kExitData) if a perturbed channel has no splines.
void perturb_document(Document& doc, const PerturbParams& params, std::uint64_t seed,
                      std::span<const std::uint32_t> nodes = {}, const std::string& only_channel = "");

}  // namespace spt
