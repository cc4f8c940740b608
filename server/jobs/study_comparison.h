#pragma once
/// @file study_comparison.h
/// Studies side by side (GET /api/studies/compare): per study and controller what overlaid
/// ECDFs of one metric need, and, where the studies share their samples (SampleMismatch), the
/// paired comparison of every two (study, controller). Knows nothing of HTTP.

#include <cstddef>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "engine/studies/study.h"
#include "engine/studies/study_statistics.h"
#include "server/jobs/study_report.h"
#include "server/jobs/study_service.h"
#include "server/store/store.h"

namespace nonholo {

/// One study of a comparison: its record, its document and its (cached) report.
struct ComparedStudy {
  StudyRecord record;
  Study study;
  std::shared_ptr<const StudyReport> report;
};

/// Run (study_a, controller_a) against run (study_b, controller_b) on the compared metric, over
/// the samples k where both ran (ComparePaired).
struct StudyPairing {
  std::size_t study_a = 0;  ///< index into StudyComparison::studies
  std::size_t controller_a = 0;
  std::size_t study_b = 0;
  std::size_t controller_b = 0;
  PairedMetric metric;
};

/// Studies compared on one metric.
struct StudyComparison {
  std::size_t metric = 0;  ///< index into SampleMetrics()
  std::vector<ComparedStudy> studies;
  /// Why the studies do not share their samples (then `pairs` is empty); nullopt when they do.
  std::optional<std::string> unpaired;
  /// When they share them: every two (study, controller) in (study, controller) order, the
  /// first before the second (pairs within one study equal the study's own paired statistics).
  std::vector<StudyPairing> pairs;
};

/// Compares the stored studies `records` (in that order) on metric `metric`. The statistics are
/// the studies' reports (StudyService::Report); the paired comparison reads every study's rows
/// of that metric (16 bytes a run). Throws std::runtime_error when a stored document cannot be
/// read.
StudyComparison CompareStudies(StudyService& studies, Store& store,
                               const std::vector<StudyRecord>& records, std::size_t metric);

}  // namespace nonholo
