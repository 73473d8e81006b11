// The native backend's C shim over SUMO's C++ library (libsumocpp, from the eclipse-sumo
// wheel): a plain C ABI, so that cosim loads it with dlopen into a scope of its own and
// libsumocpp's symbols never meet those of the Python libsumo module in the same process.
//
// Every call returns 0 when it succeeded, 1 when SUMO refused it (libsumo::TraCIException: the
// simulation goes on) and 2 when the simulation cannot be trusted any more (anything else); the
// message is then in cosim_native_error(). Calls that answer with data leave it in one buffer,
// read with cosim_native_answer() until the next call:
//   f64 and i32 little-endian, strings as u32 byte length then the bytes, lists as u32 count.
#include <libsumo/libsumo.h>

#include <cstdint>
#include <cstring>
#include <exception>
#include <memory>
#include <string>
#include <vector>

namespace {

std::string last_error;
std::string answer;
bool started = false;

// The variables of a watched vehicle's context, in the order the answer carries them.
const std::vector<int> vehicle_vars = {
    libsumo::VAR_POSITION,     libsumo::VAR_SPEED,  libsumo::VAR_ANGLE,
    libsumo::VAR_LANE_ID,      libsumo::VAR_LANE_INDEX, libsumo::VAR_LANEPOSITION,
    libsumo::VAR_LENGTH,       libsumo::VAR_WIDTH,  libsumo::VAR_DISTANCE,
};

void put_f64(double v) { answer.append(reinterpret_cast<const char*>(&v), sizeof v); }
void put_i32(int32_t v) { answer.append(reinterpret_cast<const char*>(&v), sizeof v); }
void put_count(size_t n) {
    uint32_t c = static_cast<uint32_t>(n);
    answer.append(reinterpret_cast<const char*>(&c), sizeof c);
}
void put_string(const std::string& s) {
    put_count(s.size());
    answer.append(s);
}
void put_strings(const std::vector<std::string>& list) {
    put_count(list.size());
    for (const auto& s : list) put_string(s);
}

std::vector<std::string> strings(const char* const* items, size_t n) {
    return std::vector<std::string>(items, items + n);
}

// Runs `f`, turning SUMO's exceptions into the return codes above.
template <typename F>
int guarded(F f) {
    try {
        f();
        return 0;
    } catch (const libsumo::TraCIException& e) {
        last_error = e.what();
        return 1;
    } catch (const std::exception& e) {
        last_error = e.what();
        return 2;
    } catch (...) {
        last_error = "an unknown C++ exception";
        return 2;
    }
}

template <typename R>
const R& result_as(const libsumo::TraCIResults& values, int var) {
    auto found = values.find(var);
    if (found == values.end()) throw std::runtime_error("a context result lacks a variable");
    const R* value = dynamic_cast<const R*>(found->second.get());
    if (value == nullptr) throw std::runtime_error("a context result has an unexpected type");
    return *value;
}

double double_of(const libsumo::TraCIResults& values, int var) {
    return result_as<libsumo::TraCIDouble>(values, var).value;
}

// One vehicle, as cosim's VehicleState: id, x, y, speed, angle, lane, lane index, lane
// position, length, width, distance.
void put_vehicle(const std::string& id, const libsumo::TraCIPosition& position, double speed,
                 double angle, const std::string& lane, int lane_index, double lane_position,
                 double length, double width, double distance) {
    put_string(id);
    put_f64(position.x);
    put_f64(position.y);
    put_f64(speed);
    put_f64(angle);
    put_string(lane);
    put_i32(lane_index);
    put_f64(lane_position);
    put_f64(length);
    put_f64(width);
    put_f64(distance);
}

}  // namespace

extern "C" {

const char* cosim_native_error() { return last_error.c_str(); }

const uint8_t* cosim_native_answer(size_t* len) {
    *len = answer.size();
    return reinterpret_cast<const uint8_t*>(answer.data());
}

// Starts the simulation (argv without the program name), or replaces the running one.
int cosim_native_load(const char* const* argv, size_t argc) {
    return guarded([&] {
        auto args = strings(argv, argc);
        if (started) {
            libsumo::Simulation::load(args);
        } else {
            args.insert(args.begin(), "sumo");
            libsumo::Simulation::start(args);
            started = true;
        }
    });
}

int cosim_native_add_vehicle(const char* id, const char* const* edges, size_t n,
                             const char* vtype, const char* lane, const char* pos,
                             const char* speed) {
    return guarded([&] {
        libsumo::Route::add(id, strings(edges, n));
        libsumo::Vehicle::add(id, id, vtype, "now", lane, pos, speed);
    });
}

int cosim_native_set_speed(const char* id, double speed) {
    return guarded([&] { libsumo::Vehicle::setSpeed(id, speed); });
}

int cosim_native_set_speed_mode(const char* id, int mode) {
    return guarded([&] { libsumo::Vehicle::setSpeedMode(id, mode); });
}

int cosim_native_set_lane_change_mode(const char* id, int mode) {
    return guarded([&] { libsumo::Vehicle::setLaneChangeMode(id, mode); });
}

int cosim_native_change_lane(const char* id, int lane, double duration) {
    return guarded([&] { libsumo::Vehicle::changeLane(id, lane, duration); });
}

int cosim_native_remove(const char* id) {
    return guarded([&] { libsumo::Vehicle::remove(id, libsumo::REMOVE_VAPORIZED); });
}

// Advances to `target` seconds; answers the time, the departed, arrived, colliding and
// teleporting vehicles of the whole advance, the collisions (collider, victim, type, lane,
// both speeds), and the context of `watched` (when not null and still there) in SUMO's order.
int cosim_native_step(double target, const char* watched, double radius) {
    return guarded([&] {
        libsumo::Simulation::step(target);
        answer.clear();
        const double now = libsumo::Simulation::getTime();
        put_f64(now);
        put_strings(libsumo::Simulation::getDepartedIDList());
        const auto arrived = libsumo::Simulation::getArrivedIDList();
        put_strings(arrived);
        const auto colliding = libsumo::Simulation::getCollidingVehiclesIDList();
        put_strings(colliding);
        put_strings(libsumo::Simulation::getStartingTeleportIDList());
        if (colliding.empty()) {
            put_count(0);
        } else {
            const auto collisions = libsumo::Simulation::getCollisions();
            put_count(collisions.size());
            for (const auto& c : collisions) {
                put_string(c.collider);
                put_string(c.victim);
                put_string(c.type);
                put_string(c.lane);
                put_f64(c.colliderSpeed);
                put_f64(c.victimSpeed);
            }
        }
        bool present = watched != nullptr;
        for (const auto& id : arrived) present = present && id != watched;
        if (!present) {
            put_count(0);
            return;
        }
        // For this moment alone (begin = end = now): one evaluation, as it is made.
        libsumo::Vehicle::subscribeContext(watched, libsumo::CMD_GET_VEHICLE_VARIABLE, radius,
                                           vehicle_vars, now, now);
        const auto context = libsumo::Vehicle::getContextSubscriptionResults(watched);
        put_count(context.size());
        for (const auto& [id, values] : context) {
            put_vehicle(id, result_as<libsumo::TraCIPosition>(values, libsumo::VAR_POSITION),
                        double_of(values, libsumo::VAR_SPEED),
                        double_of(values, libsumo::VAR_ANGLE),
                        result_as<libsumo::TraCIString>(values, libsumo::VAR_LANE_ID).value,
                        result_as<libsumo::TraCIInt>(values, libsumo::VAR_LANE_INDEX).value,
                        double_of(values, libsumo::VAR_LANEPOSITION),
                        double_of(values, libsumo::VAR_LENGTH),
                        double_of(values, libsumo::VAR_WIDTH),
                        double_of(values, libsumo::VAR_DISTANCE));
        }
    });
}

// Answers every vehicle in the network, in SUMO's order.
int cosim_native_vehicles() {
    return guarded([&] {
        const auto ids = libsumo::Vehicle::getIDList();
        answer.clear();
        put_count(ids.size());
        for (const auto& id : ids) {
            using libsumo::Vehicle;
            put_vehicle(id, Vehicle::getPosition(id), Vehicle::getSpeed(id),
                        Vehicle::getAngle(id), Vehicle::getLaneID(id), Vehicle::getLaneIndex(id),
                        Vehicle::getLanePosition(id), Vehicle::getLength(id),
                        Vehicle::getWidth(id), Vehicle::getDistance(id));
        }
    });
}

// Answers a vehicle's generic parameter as a string.
int cosim_native_vehicle_parameter(const char* id, const char* key) {
    return guarded([&] {
        const auto value = libsumo::Vehicle::getParameter(id, key);
        answer.clear();
        put_string(value);
    });
}

int cosim_native_save_state(const char* path) {
    return guarded([&] { libsumo::Simulation::saveState(path); });
}

// Answers the state's time.
int cosim_native_load_state(const char* path) {
    return guarded([&] {
        const double time = libsumo::Simulation::loadState(path);
        answer.clear();
        put_f64(time);
    });
}

int cosim_native_close() {
    return guarded([&] {
        if (started) {
            started = false;
            libsumo::Simulation::close();
        }
    });
}

}  // extern "C"
