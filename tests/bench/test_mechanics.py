"""``bench mechanics``: the JSON it prints."""

import json

import pytest

from drake_push.cli import main


@pytest.mark.slow
def test_bench_json_keys(capsys):
    assert main(["bench", "mechanics", "--quick", "--json"]) == 0
    r = json.loads(capsys.readouterr().out)
    assert set(r["pose_steps_per_s"]) == {"probe", "hand"}
    assert set(r["pose_steps_per_s"]["probe"]) == {"1", "100", "1000"}
    assert r["hand_push_10k_s"] > 0
    assert r["drake_over_ours"]["per_push_in_batch_of_1000"] > r["drake_over_ours"]["single_push"]
