// A 1 kHz control loop as a rig runs it: read the newest camera frame, Update, apply the field.
//
//   build/examples/closed_loop [SCENARIO.yaml] [--receding-horizon]
//
// The "rig" here is the closed-loop plant (model/plant.hpp: a swaying, mismatched cell, a
// 100 Hz camera 10 ms late, electrodes at 1 kHz); on a real rig the three marked lines talk to
// the camera and the electrodes instead. The plan is made once, before the loop, with the
// tracking reserve (control/tracking.hpp). With --receding-horizon the controller re-plans
// every 100 ms in its own thread under a wall-clock deadline, and the loop is paced in real
// time (sleep_until the next millisecond), as on a rig; Update never waits for the solver.
// Uses only the public API.
#include <chrono>
#include <cstdio>
#include <cstring>
#include <exception>
#include <memory>
#include <string>
#include <thread>

#include "galvaplan/control/closed_loop.hpp"
#include "galvaplan/control/receding_horizon.hpp"
#include "galvaplan/control/tracking.hpp"
#include "galvaplan/model/plant.hpp"
#include "galvaplan/model/scenario_reader.hpp"
#include "galvaplan/model/units.hpp"
#include "galvaplan/planners/pipeline.hpp"

#ifndef GALVAPLAN_SOURCE_DIR
#define GALVAPLAN_SOURCE_DIR "."
#endif

int main(int argc, char** argv) {
  using namespace galvaplan;
  std::string path = GALVAPLAN_SOURCE_DIR "/examples/scenarios/uturn.yaml";
  bool receding = false;
  for (int i = 1; i < argc; ++i) {
    if (std::strcmp(argv[i], "--receding-horizon") == 0) {
      receding = true;
    } else {
      path = argv[i];
    }
  }
  try {
    const model::Scenario scenario = model::ReadScenarioFile(path);
    // Plan once, with room for the controller to correct a real cell.
    // (The re-planner keeps back less of the turning authority than the tracker: it re-plans
    // for the cell as estimated.)
    const model::Scenario to_track = control::TrackingScenario(
        scenario, receding ? control::ReplanningReserve() : control::TrackingReserve{});
    const planners::PlanResult plan = planners::Plan(to_track);
    if (!plan.summary.IsSuccess()) {
      std::printf("no plan: %s\n", plan.summary.message.c_str());
      return 1;
    }
    std::printf("plan to track: %s\n", plan.summary.BriefReport().c_str());

    std::unique_ptr<control::Controller> controller;
    if (receding) {
      control::RecedingHorizonController::Options o;
      o.threaded = true;  // a rig: the solver in its own thread, under o.deadline
      controller = std::make_unique<control::RecedingHorizonController>(scenario, plan.schedule, o);
    } else {
      control::TrackingController::Options o;
      o.plan_cell = to_track.cell;  // the cell the plan was made for
      controller = std::make_unique<control::TrackingController>(plan.schedule, o);
    }

    // The rig: one cell of the reference condition.
    model::Plant rig(scenario, 60.0);
    rig.Reset(model::DrawPlantCell(scenario, /*seed=*/3, /*index=*/0), scenario.start_field);

    // What the controller knows of the rig: its loop, camera, sway (Reset may allocate: do it
    // before the loop).
    controller->Reset(control::PlantContext(scenario));

    auto next_tick = std::chrono::steady_clock::now();
    const auto period = std::chrono::microseconds(1000);
    double finished_at = -1.0;  // the controller's own judgement: done; the rig's judge gets 0.5 s
    for (long k = 0; k < 60'000 && rig.status() == model::Plant::Status::kRunning; ++k) {
      if (controller->Finished() && finished_at < 0.0) finished_at = rig.time();
      if (finished_at >= 0.0 && rig.time() > finished_at + 0.5 + rig.judge_delay()) break;
      control::Measurement m;
      m.time = rig.time();
      if (const model::CameraFrame* frame = rig.latest_frame()) {  // rig: the camera's newest
        m.valid = true;
        m.frame_time = frame->time;
        m.position = frame->position;
        m.body_angle = frame->body_angle;
      }
      const model::FieldVector field = controller->Update(m);
      rig.Step(field);  // rig: set the electrodes; here the plant steps 1 ms
      if (receding) {   // rig: wait for the next tick
        next_tick += period;
        std::this_thread::sleep_until(next_tick);
      }
      if (k % 250 == 0) {
        std::printf("t = %5.2f s  cell at (%7.1f, %7.1f) um  E = (%5.2f, %5.2f) V/cm\n", rig.time(),
                    model::units::ToMicrometres(rig.state()[0]),
                    model::units::ToMicrometres(rig.state()[1]),
                    model::units::ToVoltsPerCentimetre(field.x()),
                    model::units::ToVoltsPerCentimetre(field.y()));
      }
    }
    const char* outcome = rig.status() == model::Plant::Status::kSucceeded
                              ? "every waypoint reached"
                          : rig.status() == model::Plant::Status::kRunning ? "missed a waypoint"
                                                                           : "failed";
    std::printf("%s at t = %.3f s (the plan: %.3f s); %zu of %zu waypoints; %ld ticks clipped\n",
                outcome,
                rig.status() == model::Plant::Status::kRunning ? rig.time() : rig.decided_time(),
                plan.schedule.Duration(), rig.waypoints().next(), scenario.waypoints.size(),
                rig.clipped_ticks());
    if (receding) {
      const auto c = static_cast<control::RecedingHorizonController&>(*controller).counters();
      std::printf("re-plans: %ld asked, %ld installed, %ld failed, %ld stale, %ld worse\n",
                  c.requested, c.installed, c.failed, c.stale, c.worse);
    }
    return rig.status() == model::Plant::Status::kSucceeded ? 0 : 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "closed_loop: %s\n", e.what());
    return 2;
  }
}
