// The stage list: the server's /api/v1/stages is its only source (protocol::kStages); the
// client keeps no copy of it. Frames name their stages by index into that list.

/** Stage names in index order from a /api/v1/stages answer ([] if it has none). */
export function stageNamesFrom(answer) {
  const list = Array.isArray(answer?.stages) ? answer.stages : [];
  return [...list].sort((a, b) => a.index - b.index).map((s) => s.name);
}

/**
 * The stages a view subscribes to: the one stage shown, or the grid's stages that the server
 * has (all of them, as asked, while its list is not known: the server refuses unknown names).
 */
export function subscribedStages({ grid, stage, gridStages, stageNames }) {
  if (!grid) return [stage];
  return stageNames.length ? gridStages.filter((s) => stageNames.includes(s)) : gridStages;
}
