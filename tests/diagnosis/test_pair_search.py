"""The pair search on a two-effect case of the own generator: every pair is screened, only the best
PAIR_REFITS are fitted in full, and those are what the diagnosis reports and chooses from."""
from softgrip.diagnosis.engine import PAIR_REFITS, diagnose
from softgrip.diagnosis.logdata import load
from softgrip.diagnosis.synth.cases import draw_case, write_folder
from softgrip.plant import PlantConfig


def test_pairs_are_screened_and_only_the_best_fitted_in_full(tmp_path):
    folder = write_folder(draw_case("pump+leak", 104), tmp_path / "case", fit_seconds=25.0, hold_seconds=20.0)["folder"]
    lines = []
    d = diagnose([load(f"{folder}/fit_1.csv")], [load(f"{folder}/held_1.csv")], PlantConfig.load(f"{folder}/model.toml"),
                 progress=lines.append)
    screened = [ln for ln in lines if ln.startswith("screening")]
    assert screened, lines                               # the best single effect left a gap: pairs were searched
    n_screened = int(screened[0].split()[1])
    assert n_screened > PAIR_REFITS
    assert 1 <= len(d.pairs) <= PAIR_REFITS
    assert all(len(f.candidates) == 2 for f in d.pairs)
    assert [f.score for f in d.pairs] == sorted(f.score for f in d.pairs)
    if len(d.effects) == 2:
        assert any(f.names == d.effects or f.names == d.effects[::-1] for f in d.pairs)
