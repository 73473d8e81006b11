// The decision loop of cosim's benchmark written straight on SUMO's C++ library (libsumocpp,
// from the eclipse-sumo wheel): the floor for any bridge between SUMO and a learner.
//
//   c++ -O2 -std=c++17 -I$SUMO/include decision_loop.cpp -L$SUMO/lib64 -lsumocpp \
//       -Wl,-rpath,$SUMO/lib64 -o decision_loop        ($SUMO: the wheel's sumo/ folder)
//   decision_loop ARGS_FILE DECISIONS [--sumo-seeds S1,S2,...] [--route E1,E2]
//       [--depart-pos M] [--depart-speed V] [--start-speed V] [--clearance M] [--step-length S]
//
// `cosim bench` compiles and runs it beside its own loops. Episodes start as cosim's environment
// starts them and as scripts/reference/traci_decision_loop.py does (load with the episode's
// seed, 30 s of warm-up, the vehicles near the ego's start removed, the ego inserted and
// departed, speed mode 38 and lane-change mode 1, its first target speed, one step), untimed.
// Then up to 13 decisions of one second each, timed: setSpeed, the advance, the step's five
// events (time, departed, arrived, colliding, teleporting; the collisions when there are any),
// and the ego's surroundings (a context subscription after the advance for that moment alone),
// copied out of SUMO's results. Prints the seconds spent in decisions.
#include <libsumo/libsumo.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

namespace {

struct Options {
    std::string args_file;
    long decisions = 0;
    std::vector<long> seeds;
    std::vector<std::string> route = {"south_in", "west_out"};
    double depart_pos = 149.0, depart_speed = 9.0, start_speed = 9.0, clearance = 20.0;
    double step_length = 0.1;
};

constexpr double WARMUP_S = 30.0, RANGE_M = 180.0, MAX_INSERTION_WAIT_S = 60.0;
constexpr int DECISIONS_PER_EPISODE = 13, EGO_SPEED_MODE = 0b100110, EGO_LANE_CHANGE_MODE = 1;
const double SPEEDS[3] = {0.0, 4.5, 9.0};
const std::vector<int> CONTEXT_VARS = {
    libsumo::VAR_POSITION,   libsumo::VAR_SPEED,       libsumo::VAR_ANGLE,
    libsumo::VAR_LANE_ID,    libsumo::VAR_LANE_INDEX,  libsumo::VAR_LANEPOSITION,
    libsumo::VAR_LENGTH,     libsumo::VAR_WIDTH,       libsumo::VAR_DISTANCE,
};

// What a client keeps of each vehicle around the ego.
struct Vehicle {
    std::string id, lane;
    double x, y, speed, angle, lane_position, length, width, distance;
    int lane_index;
};

std::vector<std::string> split(const std::string& text, char sep) {
    std::vector<std::string> parts;
    std::stringstream stream(text);
    for (std::string part; std::getline(stream, part, sep);) {
        if (!part.empty()) parts.push_back(part);
    }
    return parts;
}

Options parse(int argc, char** argv) {
    if (argc < 3) throw std::runtime_error("usage: decision_loop ARGS_FILE DECISIONS [options]");
    Options o;
    o.args_file = argv[1];
    o.decisions = std::stol(argv[2]);
    for (int i = 3; i + 1 < argc; i += 2) {
        const std::string flag = argv[i], value = argv[i + 1];
        if (flag == "--sumo-seeds") {
            for (const auto& s : split(value, ',')) o.seeds.push_back(std::stol(s));
        } else if (flag == "--route") {
            o.route = split(value, ',');
        } else if (flag == "--depart-pos") {
            o.depart_pos = std::stod(value);
        } else if (flag == "--depart-speed") {
            o.depart_speed = std::stod(value);
        } else if (flag == "--start-speed") {
            o.start_speed = std::stod(value);
        } else if (flag == "--clearance") {
            o.clearance = std::stod(value);
        } else if (flag == "--step-length") {
            o.step_length = std::stod(value);
        } else {
            throw std::runtime_error("unknown option " + flag);
        }
    }
    return o;
}

bool contains(const std::vector<std::string>& list, const std::string& id) {
    for (const auto& item : list) {
        if (item == id) return true;
    }
    return false;
}

// The episode's start, untimed; the simulated time after it, or a negative time (no start).
double start_episode(const Options& o, std::vector<std::string> args, long seed) {
    args.push_back("--seed");
    args.push_back(std::to_string(seed));
    libsumo::Simulation::load(args);
    libsumo::Simulation::step(WARMUP_S);
    for (const auto& v : libsumo::Vehicle::getIDList()) {
        if (libsumo::Vehicle::getRoadID(v) == o.route[0] &&
            std::abs(libsumo::Vehicle::getLanePosition(v) - o.depart_pos) < o.clearance) {
            libsumo::Vehicle::remove(v);
        }
    }
    libsumo::Route::add("ego_route", o.route);
    libsumo::Vehicle::add("ego", "ego_route", "ego", "now", "first", std::to_string(o.depart_pos),
                          std::to_string(o.depart_speed));
    double now = libsumo::Simulation::getTime();
    const double deadline = now + MAX_INSERTION_WAIT_S;
    while (true) {
        libsumo::Simulation::step(now + o.step_length);
        now = libsumo::Simulation::getTime();
        if (contains(libsumo::Simulation::getDepartedIDList(), "ego")) break;
        if (now >= deadline) return -1.0;
    }
    libsumo::Vehicle::setSpeedMode("ego", EGO_SPEED_MODE);
    libsumo::Vehicle::setLaneChangeMode("ego", EGO_LANE_CHANGE_MODE);
    libsumo::Vehicle::setSpeed("ego", o.start_speed);
    libsumo::Simulation::step(now + o.step_length);
    return libsumo::Simulation::getTime();
}

template <typename R>
const R& value(const libsumo::TraCIResults& results, int var) {
    return *static_cast<const R*>(results.at(var).get());
}

// One decision; whether the ego is still there.
bool decide(int k, double now, std::vector<Vehicle>& around) {
    libsumo::Vehicle::setSpeed("ego", SPEEDS[k % 3]);
    libsumo::Simulation::step(now);
    const double time = libsumo::Simulation::getTime();
    const auto departed = libsumo::Simulation::getDepartedIDList();
    const auto arrived = libsumo::Simulation::getArrivedIDList();
    const auto colliding = libsumo::Simulation::getCollidingVehiclesIDList();
    const auto teleporting = libsumo::Simulation::getStartingTeleportIDList();
    if (!colliding.empty()) libsumo::Simulation::getCollisions();
    if (contains(arrived, "ego")) return false;
    libsumo::Vehicle::subscribeContext("ego", libsumo::CMD_GET_VEHICLE_VARIABLE, RANGE_M,
                                       CONTEXT_VARS, time, time);
    around.clear();
    for (const auto& [id, r] : libsumo::Vehicle::getContextSubscriptionResults("ego")) {
        const auto& position = value<libsumo::TraCIPosition>(r, libsumo::VAR_POSITION);
        around.push_back(Vehicle{
            id,
            value<libsumo::TraCIString>(r, libsumo::VAR_LANE_ID).value,
            position.x,
            position.y,
            value<libsumo::TraCIDouble>(r, libsumo::VAR_SPEED).value,
            value<libsumo::TraCIDouble>(r, libsumo::VAR_ANGLE).value,
            value<libsumo::TraCIDouble>(r, libsumo::VAR_LANEPOSITION).value,
            value<libsumo::TraCIDouble>(r, libsumo::VAR_LENGTH).value,
            value<libsumo::TraCIDouble>(r, libsumo::VAR_WIDTH).value,
            value<libsumo::TraCIDouble>(r, libsumo::VAR_DISTANCE).value,
            value<libsumo::TraCIInt>(r, libsumo::VAR_LANE_INDEX).value,
        });
    }
    return !around.empty();
}

}  // namespace

int main(int argc, char** argv) {
    try {
        const Options o = parse(argc, argv);
        std::ifstream file(o.args_file);
        std::vector<std::string> args;
        for (std::string line; std::getline(file, line);) {
            if (!line.empty()) args.push_back(line);
        }
        // The episode's seed replaces any in the file.
        std::vector<std::string> base;
        for (size_t i = 0; i < args.size(); i++) {
            if (args[i] == "--seed") {
                i++;
            } else {
                base.push_back(args[i]);
            }
        }
        auto first = base;
        first.insert(first.begin(), "sumo");
        libsumo::Simulation::start(first);
        double timed = 0;
        long done = 0;
        std::vector<Vehicle> around;
        for (long episode = 0; done < o.decisions; episode++) {
            const long seed = o.seeds.empty() ? episode + 1 : o.seeds[episode % o.seeds.size()];
            double now = start_episode(o, base, seed);
            if (now < 0) continue;
            for (int k = 0; k < DECISIONS_PER_EPISODE && done < o.decisions; k++) {
                const auto started = std::chrono::steady_clock::now();
                now += 1.0;
                const bool present = decide(k, now, around);
                timed += std::chrono::duration<double>(std::chrono::steady_clock::now() - started)
                             .count();
                done++;
                if (!present) break;
            }
        }
        libsumo::Simulation::close();
        std::printf("%.9f\n", timed);
        return 0;
    } catch (const std::exception& e) {
        std::fprintf(stderr, "decision_loop: %s\n", e.what());
        return 1;
    }
}
