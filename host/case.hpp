// host/case.hpp -- case files (TOML): the parsed, validated description of one run (DESIGN sec. 5).
//
// Every key is read through CaseReader, which checks its type and range and marks it as used; any
// key left unused afterwards is a misspelling or an unsupported key, and loading fails with
// CaseError (exit code 2) naming the file, the key and the problem. No silent defaults for typos.
#pragma once

#include <array>
#include <map>
#include <optional>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "cakeflow/coupling_kernels.hpp"  // DragLaw
#include "projection.hpp"                 // Preconditioner

namespace cakeflow {

// A bad case/data file or CLI input: reported as "FILE: KEY: PROBLEM", exit code 2.
class CaseError : public std::runtime_error {
 public:
  CaseError(const std::string& file, const std::string& key, const std::string& problem)
      : std::runtime_error(file + ": " + (key.empty() ? "" : key + ": ") + problem)
  {
  }
};

// The named choices of a case file, parsed once in case.cpp by a name-to-enum table (name_of gives
// the name back for outputs); nothing else compares their names.
enum class ExperimentKind { Collision, Settling, Packing, FixedBed, Consolidation, Suspension };
enum class RestitutionModel { Constant, Stokes };  // Stokes: Eq. 3.7 (sec. 4.3.3.3)
// The load of the Coulomb limit and the rolling torque with JKR adhesion: the net normal force
// |f_el - F_JKR| of Eqs. 2.45, 2.53, 2.56 (the seed's), or Thornton-Yin's f_el + F_JKR.
enum class AdhesiveLoad { Net, ThorntonYin };
enum class FluidBoundary { Sedimentation, Consolidation, Periodic };  // Table 4.1
enum class VoidFractionMethod {
  Divided,
  DividedLinear
};  // Eq. 2.71: nearest-cell or linear points
enum class CollisionTarget { Wall, Particle };
enum class BedSource { Prescribed, Packing };
// The drag closure (drag.model) is the kernels' DragLaw; the CG preconditioner (fluid.preconditioner)
// the projection's Preconditioner.

const char* name_of(ExperimentKind k);
const char* name_of(RestitutionModel m);
const char* name_of(AdhesiveLoad a);
const char* name_of(FluidBoundary b);
const char* name_of(VoidFractionMethod m);
const char* name_of(CollisionTarget t);
const char* name_of(BedSource s);
const char* name_of(DragLaw d);
const char* name_of(Preconditioner p);
// The kind named `name`, or none (for names outside case files, e.g. a calibration dataset's).
std::optional<ExperimentKind> experiment_kind(const std::string& name);

struct SpeciesSpec {
  std::string name;
  double diameter = 0.0;        // m
  double density = 2500.0;      // kg/m^3
  double youngs_modulus = 1e8;  // Pa
  double poisson_ratio = 0.3;
  long count = -1;              // number of particles, or
  double mass = -1.0;           // total mass of this species [kg], or
  double mass_fraction = -1.0;  // fraction of [particles] total_mass
  // A multisphere clump (shape = {...}, sec. 2.4.3): its sub-spheres (x, y, z, r) [m] in the
  // species' frame; empty for a sphere. `diameter` is then the volume-equivalent diameter,
  // computed from the union (host/clump_properties.hpp).
  std::vector<std::array<double, 4>> spheres;
  bool clump() const { return !spheres.empty(); }
};

struct InteractionSpec {
  double restitution = 0.1;
  double sliding_friction = 0.6;
  double rolling_friction = 0.002;
  double work_of_adhesion = 0.0;
  AdhesiveLoad adhesive_load = AdhesiveLoad::Net;  // sliding/rolling load with adhesion
  RestitutionModel restitution_model = RestitutionModel::Constant;
  double stokes_impact_velocity =
      0.0;  // m/s, impact speed of Eq. 3.1 for "stokes"; 0: terminal velocity
};

// The blocks of a case file, one struct per TOML table (docs/cases.md has every key).

struct DomainSpec {                               // [domain]
  std::array<double, 3> size{3e-3, 3e-3, 12e-3};  // m (domain.units = "diameters" scales it)
  std::array<bool, 3> periodic{true, true, false};
  double cell_size = 0.0;  // fluid cell [m]; 0: about 3 d_p (sec. 4.3.1)
  std::array<double, 3> gravity{0.0, 0.0, -9.81};
  bool bottom_wall = true;
  bool top_wall = true;
};

struct TimeSpec {  // [time]
  double dt = 5e-7;
  double end = 0.5;
  double fluid_dt = 0.0;      // 0: kDefaultCouplingSteps x dt (host/simulation.hpp, Eq. 2.65)
  double max_velocity = 0.0;  // expected largest impact velocity for Eq. 2.70; 0: estimated
};

struct FluidSpec {  // [fluid]
  bool enabled = false;
  double density = 1000.0;
  double viscosity = 1e-3;
  double inlet_velocity = 0.0;  // superficial velocity entering at the top inlet [m/s]
  FluidBoundary boundary = FluidBoundary::Sedimentation;
  Preconditioner preconditioner = Preconditioner::Multigrid;
  double cg_tolerance = 1e-10;  // relative residual of the pressure CG
  long cg_max_iterations = 500;
  double upwind = 1.0;   // 0 central ... 1 hybrid upwind advection
  double courant = 0.5;  // CFL number limit of the fluid step (Eq. 2.66)
  VoidFractionMethod void_fraction = VoidFractionMethod::DividedLinear;  // 29 points (Eq. 2.71)
  int cells[3] = {0, 0, 0};  // grid: cells per axis (from domain.cell_size)
  double h[3] = {0, 0, 0};   // cell size per axis [m]
};

struct ParticlesSpec {  // [particles]
  double total_mass = -1.0;
  int contact_capacity = 16;  // history slots per particle
  double skin = 0.25;         // neighbour skin, x largest diameter
};

struct WallSpec {                // [wall] material
  double youngs_modulus = -1.0;  // -1: the first species' value
  double poisson_ratio = -1.0;
};

struct LubricationSpec {  // [lubrication] (coupled runs only; must stay disabled in dry runs)
  bool enabled = false;
  double cutoff = 0.001;
  double roughness = 0.01;
  bool amplification = true;
};

struct DragSpec {  // [drag]
  DragLaw model = DragLaw::Beetstra;
  PolyFactor polydisperse = PolyFactor::ModelA;  // Beetstra's factor: Model A (erratum) or seed
  double ergun_viscous = 150.0;  // Ergun coefficients for drag.model = "ergun" (Eq. 2.31)
  double ergun_inertial = 1.75;
  double column_diameter = 0.0;   // m, bounded column for the wall hindrance factor; 0: none
  double wall_exponent = 4.0;     // exponent of the Francis wall factor
  double voidage_exponent = 0.0;  // Di Felice chi override; 0: his Re-dependent chi
  bool self_induced = false;      // self-induced velocity correction (dilute limit only)
};

struct BedSpec {                             // [bed] of a fixed_bed case
  BedSource source = BedSource::Prescribed;  // Packing: a DEM-poured bed, then frozen
  double void_fraction = 0.0;                // prescribed: uniform void fraction up to height
  double height = 0.0;
};

struct OutputSpec {  // [output]
  double snapshot_interval = 0.01;
  double checkpoint_interval = 0.1;
  double series_interval = 0.0;  // 0: snapshot_interval / 10
};

struct InsertionSpec {  // [insertion]: region of random insertion (default: the whole domain)
  std::array<double, 3> min{0, 0, 0};
  std::array<double, 3> max{0, 0, 0};
  bool region_set = false;
};

struct ExperimentSpec {  // [experiment] (besides kind)
  // collision
  CollisionTarget target = CollisionTarget::Wall;
  double impact_velocity = 0.1;  // m/s, relative approach speed
  double impact_angle = 0.0;     // degrees from the normal
  double initial_gap = 1e-6;     // m, surface gap at the start
  double release_height = 0.0;   // m, used by the liquid collision case
  // settling of a clump: its main axis (the smallest principal moment's) at this angle from the
  // horizontal x axis, in the x-z plane, at the release [degrees]
  double tilt = 45.0;
  // packing
  double settle_velocity = 1e-4;  // settled when KE < N 1/2 m v^2 with this v [m/s]
  bool settle_rotation = false;   // include the rotational KE in the settling criterion
  double check_interval = 5e-3;   // s between settling checks
  double min_time = -1.0;         // s; -1: free-fall time across the domain
  // consolidation (flow through the live bed after the pour), fixed_bed
  double min_flow_time = 0.02;     // s of live flow before the steady-state test
  double flow_ramp_time = 0.0;     // s: consolidation inlet velocity ramped 0 -> U (0: a step)
  double steady_tolerance = 1e-8;  // fixed_bed: steady when dp/H changes less than this per step
};

struct Case {
  std::string file;  // path as given
  std::string name;  // file stem
  ExperimentKind kind = ExperimentKind::Packing;

  DomainSpec domain;
  TimeSpec time;
  FluidSpec fluid;
  std::vector<SpeciesSpec> species;  // [species.NAME], biggest first
  ParticlesSpec particles;
  WallSpec wall;
  // [interaction] defaults and [interaction.A-B] (B may be "wall", index species.size())
  InteractionSpec interaction;
  std::map<std::pair<int, int>, InteractionSpec> pair_interaction;
  LubricationSpec lubrication;
  DragSpec drag;
  BedSpec bed;
  OutputSpec output;
  long seed = 1;  // [random]
  InsertionSpec insertion;
  ExperimentSpec experiment;

  // Which keys came from --set (for messages).
  std::vector<std::string> overrides;
};

// Loads FILE with `--set key.path=value` overrides applied first. Throws CaseError.
Case load_case(const std::string& file, const std::vector<std::string>& sets = {});

// Index of a species by name, -1 if absent.
int species_index(const Case& c, const std::string& name);

}  // namespace cakeflow
