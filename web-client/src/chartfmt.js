// Tick labels for the stats chart: as many decimals as the tick step needs, so neighbouring ticks
// never print the same text (0.5 s steps rounded to whole seconds read "1s 1s 2s 2s").
/** Decimals that tell apart values `incr` apart. */
export function decimalsFor(incr) {
  if (!(incr > 0) || incr >= 1) return 0;
  return Math.min(6, Math.ceil(-Math.log10(incr) - 1e-9));
}

/** Labels for tick values `splits` spaced `incr` apart; thousands as "1.5k". */
export function tickLabels(splits, incr, suffix = '') {
  const big = splits.some((v) => Math.abs(v) >= 1000);
  const scale = big ? 1000 : 1;
  const d = decimalsFor(incr / scale);
  return splits.map((v) => `${(v / scale).toFixed(d)}${big ? 'k' : ''}${suffix}`);
}
