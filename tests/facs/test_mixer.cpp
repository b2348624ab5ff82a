#include <doctest/doctest.h>

#include <map>
#include <string>

#include "facs/mixer.hpp"

using namespace facsimile::facs;

namespace {

// The muscles and values of the paper's Tables 2 and 3 (AUa, AUb, AUc).
ChannelSet tableChannels() {
    return ChannelSet({{"Left_Zygomatic_Major", 0, 2},
                       {"Left_Angular_Depressor", 0, 2},
                       {"Left_Frontalis_Inner", 0, 2}});
}

std::vector<Contribution> tableContributions() {
    return {
        {"AUa",
         AuKey(1),
         1.0f,
         Side::Both,
         {{"Left_Zygomatic_Major", 1.2f}, {"Left_Angular_Depressor", 0.8f}}},
        {"AUb", AuKey(2), 1.0f, Side::Both, {{"Left_Angular_Depressor", 0.2f}}},
        {"AUc",
         AuKey(4),
         1.0f,
         Side::Both,
         {{"Left_Zygomatic_Major", 0.6f},
          {"Left_Angular_Depressor", 1.4f},
          {"Left_Frontalis_Inner", 0.9f}}},
    };
}

}  // namespace

TEST_CASE("the average mixer reproduces the paper's Table 2") {
    const ContributionTable table = mix(tableContributions(), tableChannels(), MixerKind::Average);
    CHECK(table.labels == std::vector<std::string>{"AUa", "AUb", "AUc"});
    CHECK(table.channels == std::vector<std::string>{"Left_Zygomatic_Major",
                                                     "Left_Angular_Depressor",
                                                     "Left_Frontalis_Inner"});
    CHECK(table.values[0] == std::vector<float>{1.2f, 0.0f, 0.6f});
    CHECK(table.values[1] == std::vector<float>{0.8f, 0.2f, 1.4f});
    CHECK(table.values[2] == std::vector<float>{0.0f, 0.0f, 0.9f});
    CHECK(table.active == std::vector<int>{2, 3, 1});
    CHECK(table.mixedValue("Left_Zygomatic_Major") == doctest::Approx(0.9).epsilon(1e-6));
    CHECK(table.mixedValue("Left_Angular_Depressor") == doctest::Approx(0.8).epsilon(1e-6));
    CHECK(table.mixedValue("Left_Frontalis_Inner") == doctest::Approx(0.9).epsilon(1e-6));
    CHECK(*table.column("AUc") == 2);
    CHECK(table.mixedValue("Jaw") == 0.0f);
}

TEST_CASE("the maximum mixer reproduces the paper's Table 3") {
    const ContributionTable table = mix(tableContributions(), tableChannels(), MixerKind::Maximum);
    CHECK(table.mixed == std::vector<float>{1.2f, 1.4f, 0.9f});
}

TEST_CASE("mixers leave unused channels at zero and keep a lone value whole") {
    const ChannelSet channels({{"Jaw", 0, 1}, {"Mentalis", 0, 2}, {"Twist", -1, 1}});
    const std::vector<Contribution> one{{"26", AuKey(26), 1.0f, Side::Both, {{"Jaw", 0.7f}}}};
    for (MixerKind kind : {MixerKind::Average, MixerKind::Maximum}) {
        const ContributionTable table = mix(one, channels, kind);
        CHECK(table.mixed == std::vector<float>{0.7f, 0.0f, 0.0f});
    }
    CHECK(mix({}, channels, MixerKind::Average).mixed == std::vector<float>{0, 0, 0});

    // On a signed channel the maximum is the largest magnitude, so a negative pull is not lost.
    const std::vector<Contribution> signed_values{
        {"a", AuKey(30), 1.0f, Side::Both, {{"Twist", -0.8f}}},
        {"b", AuKey(29), 1.0f, Side::Both, {{"Twist", 0.3f}}}};
    CHECK(mix(signed_values, channels, MixerKind::Maximum).mixedValue("Twist") == -0.8f);
    CHECK(mix(signed_values, channels, MixerKind::Average).mixedValue("Twist") ==
          doctest::Approx(-0.25));

    const std::vector<Contribution> stray{{"x", AuKey(1), 1.0f, Side::Both, {{"Nose", 1.0f}}}};
    CHECK_THROWS_AS(mix(stray, channels, MixerKind::Average), std::invalid_argument);
}

TEST_CASE("degree of activation scales by intensity and filters by side") {
    const std::map<std::string, float> recorded{{"Left_Zygomatic_Major", 1.2f},
                                                {"Right_Zygomatic_Major", 1.0f},
                                                {"Orbicularis_Oris", 0.8f},
                                                {"Jaw", 0.4f}};
    CHECK(scaledActivations(recorded, 1.0f, Side::Both) == recorded);

    const auto half = scaledActivations(recorded, 0.5f, Side::Both);
    CHECK(half.at("Left_Zygomatic_Major") == doctest::Approx(0.6));
    CHECK(half.at("Right_Zygomatic_Major") == doctest::Approx(0.5));
    CHECK(half.at("Jaw") == doctest::Approx(0.2));

    const auto left = scaledActivations(recorded, 1.0f, Side::Left);
    CHECK(left.at("Left_Zygomatic_Major") == 1.2f);
    CHECK(left.count("Right_Zygomatic_Major") == 0);
    CHECK(left.at("Orbicularis_Oris") == doctest::Approx(0.4));  // unsided: halved
    CHECK(left.at("Jaw") == doctest::Approx(0.2));

    const auto right = scaledActivations(recorded, 0.6f, Side::Right);
    CHECK(right.count("Left_Zygomatic_Major") == 0);
    CHECK(right.at("Right_Zygomatic_Major") == doctest::Approx(0.6));
    CHECK(right.at("Orbicularis_Oris") == doctest::Approx(0.24));

    CHECK(scaledActivations(recorded, 0.0f, Side::Both).empty());
}

TEST_CASE("channel sides come from the Left_/Right_ prefix") {
    CHECK(channelSide("Left_Orbicularis_Oculi") == ChannelSide::Left);
    CHECK(channelSide("Right_Risorius") == ChannelSide::Right);
    CHECK(channelSide("Orbicularis_Oris") == ChannelSide::Unsided);
    CHECK(channelSide("Jaw") == ChannelSide::Unsided);
    CHECK(channelSide("Leftover") == ChannelSide::Unsided);
}

TEST_CASE("contribution labels read like tokens") {
    CHECK(contributionLabel(AuKey(12), 1.0f, Side::Both) == "12");
    CHECK(contributionLabel(AuKey(12), 0.6f, Side::Left) == "L12C");
    CHECK(contributionLabel(AuKey({1, 2}), 1.0f, Side::Both) == "(1+2)");
    CHECK(contributionLabel(AuKey({1, 2}), 0.4f, Side::Right) == "R(1+2)B");
    CHECK(contributionLabel(AuKey({1, 4}), 0.75f, Side::Both) == "(1+4):0.75");
}

TEST_CASE("mixer kinds parse by name") {
    CHECK(parseMixerKind("average") == MixerKind::Average);
    CHECK(parseMixerKind("MAX") == MixerKind::Maximum);
    CHECK_FALSE(parseMixerKind("sum"));
    CHECK(mixerName(MixerKind::Maximum) == "maximum");
}

TEST_CASE("channel sets reject bad definitions") {
    CHECK_THROWS_AS(ChannelSet({{"Jaw", 0, 1}, {"Jaw", 0, 1}}), std::invalid_argument);
    CHECK_THROWS_AS(ChannelSet({{"", 0, 1}}), std::invalid_argument);
    CHECK_THROWS_AS(ChannelSet({{"Jaw", 1, 0}}), std::invalid_argument);
    const ChannelSet channels({{"Jaw", 0, 1}, {"Mentalis", 0, 2}});
    CHECK(*channels.indexOf("Mentalis") == 1);
    CHECK(channels.find("Nose") == nullptr);
    CHECK(channels.find("Mentalis")->max_value == 2.0f);
}
