"""Assertions on what notebooks/06_section5_teleoperation shows (Sec. V rerun), each with its own reason."""

PAPER_WINDOW = (40.0, 50.0)  # s: "most noticeable between t = 40 [s] and t = 50 [s]" (Sec. V)
PAPER_REGAIN = 52.0          # s: "observed at t = 52 [s]" (Sec. V)
SLACK = 1.0                  # s: the paper reads its times off a plot; a second either way is the same reading


def check(results: dict) -> None:
    """Check the numbers of notebook 06."""
    # the scenario's operator input was chosen to put the formation at the obstacle in the paper's window:
    # the peak of the potential's error must fall inside it, its half-maximum window within a second of it
    assert PAPER_WINDOW[0] <= results["peak_time"] <= PAPER_WINDOW[1], results["peak_time"]
    assert results["window_start"] >= PAPER_WINDOW[0] - SLACK and results["window_end"] <= PAPER_WINDOW[1] + SLACK
    assert abs(results["regain_time"] - PAPER_REGAIN) <= SLACK, results["regain_time"]
    # the error is reflected: by hand, K * (error) with K = 10 1/s and an error of tens of cm gives m/s
    assert results["force_peak"] > 1.0 and results["peak_excess"] > 0.1
    # collisions: the formation is kept outside r = 2.5 m, the robots (4.2 m from it) are not
    assert results["potential_r"] == 2.5
    assert results["min_distance_fixed"] > 2.5 and results["min_distance_moving"] > 2.5
    assert min(results["min_robot_distance_fixed"], results["min_robot_distance_moving"]) < 2.5
    # robots keep their places to within 10 % of the formation's 4.2 m radius
    assert results["max_robot_error"] < 0.42
    # the master stops at 56 s; the slowest mode (about 7-10 s) leaves centimetres at 100 s
    assert results["horizon"] == 100.0 and results["final_sync_error"] < 0.05
    # the same statements hold for the other offsets tried
    for peak, regain, clear in zip(results["robust_peak_times"], results["robust_regain_times"],
                                   results["robust_clearances"]):
        assert PAPER_WINDOW[0] <= peak <= PAPER_WINDOW[1] and abs(regain - PAPER_REGAIN) <= SLACK and clear > 2.5
    v = results["verdicts"]
    assert v["sec5-error-reflected"] == "numerically-supported"
    assert v["sec5-error-window"] == "conditional" and v["sec5-sync-regained"] == "conditional"
    assert v["sec5-ramp-lag"] == "conditional" and v["sec3d-robots-evade"] == "conditional"
    assert v["sec5-formation-avoids"] == "numerically-supported"
    # 81 frames: write_animation's default, evenly spaced over the horizon
    assert results["gif_frames"] == 81
    # widgets for the delay, the gain and the operator's input (start, stop, goal), run only on demand
    assert {"delay T [s]", "gain K [1/s]", "walk from [s]", "walk until [s]", "goal x [m]",
            "goal y [m]"} == set(results["sliders"])
    assert results["has_run_button"]
