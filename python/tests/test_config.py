import json

import pytest

import nasrl


def test_every_cpp_field_is_an_attribute_with_the_reference_default():
    config = nasrl.PpoConfig()
    assert set(config.to_dict()) == set(nasrl._core.PPO_CONFIG_FIELDS)
    assert len(nasrl._core.PPO_CONFIG_FIELDS) == 35
    for name in nasrl._core.PPO_CONFIG_FIELDS:
        assert getattr(config, name) == config.to_dict()[name]
    assert (config.num_envs, config.learning_rate, config.sampler) == (128, 0.00295, "biased")
    assert config.policy_hidden == [64, 64]


def test_dict_and_json_round_trips_keep_every_field(tmp_path):
    config = nasrl.PpoConfig(num_envs=32, gamma=0.95, lr_schedule="constant", clip_mode="inverse",
                             policy_hidden=[8], seed=2**63 + 5, csv_log="log.csv")
    assert nasrl.PpoConfig.from_dict(config.to_dict()) == config
    assert nasrl.PpoConfig.from_json(config.to_json()) == config
    assert json.loads(config.to_json())["seed"] == 2**63 + 5
    config.save(tmp_path / "config.json")
    assert nasrl.PpoConfig.load(tmp_path / "config.json") == config
    assert config.copy() == config and config.copy() is not config


def test_attributes_are_checked_as_the_json_loader_checks_them():
    config = nasrl.PpoConfig()
    with pytest.raises(nasrl.Error, match=r"key 'epochs' has value 2.5, expected an integer"):
        config.epochs = 2.5
    with pytest.raises(ValueError, match="unknown key 'epoch'"):
        nasrl.PpoConfig(epoch=3)
    with pytest.raises(nasrl.Error, match='parse_sampling_mode: "greedy", expected uniform, biased or sequential'):
        config.sampler = "greedy"
    assert config.epochs == 2 and config.sampler == "biased"  # refused values change nothing
    config.std_mode = "vsd"
    assert config.std_mode == "vsd"


def test_validation_raises_the_cpp_texts():
    with pytest.raises(nasrl.Error) as error:
        nasrl.PpoConfig(num_envs=30).validate(groups=16)
    assert str(error.value) == "PpoConfig: num_envs = 30 is not divisible by the 16 architectures per iteration"
    with pytest.raises(nasrl.Error) as error:
        nasrl.PpoConfig(gamma=1.5).validate()
    assert str(error.value) == "PpoConfig: gamma = 1.5, expected (0, 1]"
    with pytest.raises(nasrl.Error, match="PpoConfig: num_envs = 0, expected > 0"):
        nasrl.Ppo(nasrl.PpoConfig(num_envs=0))
    nasrl.PpoConfig().validate(groups=16)


def test_seed_streams_are_the_cpp_table():
    assert nasrl._core.SEED_STREAMS["evaluation_envs"] == 1000
    assert nasrl._core.stream_seed(42, "evaluation_envs") == 1042
    assert nasrl._core.stream_seed(42, "confirmation") == 42 + nasrl._core.SEED_STREAMS["confirmation"]
    with pytest.raises(nasrl.Error, match="no stream 'episodes', expected one of probe"):
        nasrl._core.stream_seed(42, "episodes")
