#pragma once
/// @file study_service_active.h
/// What the batches of one study a worker has taken share (StudyService::Active): its
/// expansion, its shard, which samples are stored and claimed, and how it is being stopped.
/// Shared by the study service's lifecycle (study_service.cc) and its tuning batches
/// (study_service_tuning.cc); nothing else includes it.

#include <atomic>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "engine/studies/study.h"
#include "engine/studies/tuning.h"
#include "server/jobs/study_service.h"

namespace nonholo {

/// A study a worker has taken: what its batches share.
struct StudyService::Active {
  std::int64_t id = 0;
  std::unique_ptr<const StudyExpansion> expansion;
  std::unique_ptr<const TuningProblem> tuning;  ///< design "optimize" only
  StudyShard shard;
  std::vector<bool> stored;       ///< per sample: its rows are stored
  std::uint64_t next = 0;         ///< samples below `next` are stored, claimed or not in the shard
  int in_flight = 0;              ///< batches running
  std::uint64_t samples_run = 0;  ///< samples run here (whole ones)
  std::atomic<bool> cancel{false};  ///< stops the simulations of its batches
  bool cancel_requested = false;
  bool deleting = false;
  bool concluding = false;  ///< Conclude() has begun; it stays in active_ until stored
  bool reposted = false;    ///< posted again (resumed) while concluding: Conclude posts it
  std::string error;        ///< why it failed; empty unless it did
};

}  // namespace nonholo
