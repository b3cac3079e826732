import logging

import pytest
import torch

from torchrl_srl.modules import make_srl_model
from torchrl_srl.objectives import (
    PAPER_TERMS,
    SRL_TERMS,
    SlownessLoss,
    make_srl_terms,
    register_srl_term,
    supported_terms,
)


@pytest.fixture
def scratch_registry(monkeypatch):
    """Registrations made by a test are dropped after it."""
    monkeypatch.setattr(SRL_TERMS, "_entries", dict(SRL_TERMS._entries))


def test_every_paper_term_is_registered():
    assert set(PAPER_TERMS) <= set(SRL_TERMS)


def test_a_registered_term_is_built_by_name_with_probe_and_its_options(
    scratch_registry, transitions
):
    register_srl_term("slowness_sum", lambda model, **options: SlownessLoss(**options))
    model = make_srl_model(("track", "car"))
    terms = make_srl_terms(
        model,
        ["slowness_sum"],
        probe=["slowness_sum"],
        options={"slowness_sum": {"reduction": "sum"}},
    )
    term = terms["slowness_sum"]
    assert term.probe and term.reduction == "sum"
    td = transitions(4, ("track", "car"))
    model.transition_encoder(td)
    assert torch.isfinite(term(td)["loss_slowness"])


def test_terms_the_model_cannot_have_are_dropped_with_a_warning_and_typos_fail(caplog):
    model = make_srl_model(("track", "car"))
    with caplog.at_level(logging.WARNING):
        kept = supported_terms(["autoencoding_pixels", "slowness"], model)
    assert kept == ["slowness"]
    assert "autoencoding_pixels" in caplog.text
    with pytest.raises(ValueError, match=r"unknown SRL term 'slownes': expected one of \("):
        supported_terms(["slownes"], model)


def test_options_for_a_term_that_is_not_built_are_an_error():
    with pytest.raises(ValueError, match=r"options names terms \['diversity'\]"):
        make_srl_terms(make_srl_model(("track",)), ["slowness"], options={"diversity": {}})
