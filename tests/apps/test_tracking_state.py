import math

from armsight.apps._tracking import RECORDS_KEEP, TrackingState, TrackRecord


def test_records_are_bounded_and_the_error_sums_exact():
    st = TrackingState()
    heard = []
    st.listeners.append(heard.append)
    n = RECORDS_KEEP + 500
    errs = []
    for i in range(n):
        centre = None if i % 7 == 0 else (320.0 + (i % 11), 240.0 - (i % 5))
        st.add(TrackRecord(i / 30.0, centre), (640, 480))
        if centre is not None:
            errs.append(math.hypot(i % 11, i % 5))
    assert len(st.records) == RECORDS_KEEP and st.records[-1].stamp == (n - 1) / 30.0
    assert len(heard) == n
    assert st.seen_frames == len(errs)
    assert math.isclose(st.err_rms_px, math.sqrt(sum(e * e for e in errs) / len(errs)))
    assert math.isclose(st.err_sum_px, sum(errs)) and st.err_max_px == max(errs)
    assert TrackingState().err_rms_px is None
