"""Protocol version. A receiver rejects any message whose major version differs from its own."""

PROTOCOL_MAJOR = 1
PROTOCOL_MINOR = 8  # 1: PolicySpec.lstm_hidden, TrajectoryChunk.policy_state, kind squashed_gaussian;
# 2: PolicySpec.obs_norm, PolicySpec.critic_full;
# 3: SampleReport.sample_limit and .actors, MixingState.credits (off-policy credit pacing);
# 4: PolicySpec.obs_norm on recurrent policies (tensors obs_mean, obs_std, critic_mean, critic_std);
# 5: SampleReport.iteration_start_samples (on-policy: where the current batch began);
# 6: PolicyWeights.epoch and SampleReport.epoch (the learner's incarnation: actors take a newer epoch
# even at an older version, the scheduler a newer epoch's counts even when they are behind);
# 7: MixingState.schedule (ScheduleSpec: the schedule the scheduler holds and the learner iteration it
# applies from; the learner takes its schedule from it, not from set_schedule)
# 8: TrajectoryBulk (many chunks in one message, on the chunk channel) and PolicyWeights.minor (the learner's
# minor: actors send bulks only to a learner that says 8 or more)
