/* Inner multiply-accumulate loops of the DSP path (kernels_arm_dsp.cpp), in Thumb-2 assembly:
 * with every register in use the compiler spilled loop counters and split paired loads, which
 * cost ~25% more instructions per MAC. Each loop takes k4-interleaved weights (a word holds
 * four int8 weights of one output for four consecutive inputs) and activations already
 * widened to int16 lane pairs (x0, x2), (x1, x3); SXTB16 / SXTB16 ROR 8 widen the weights to
 * the matching pairs and SMLAD adds two products per instruction.
 *
 * void sf_dsp_fc_mac4(const int8_t* w, const uint32_t* x, uint32_t groups, uint32_t w_stride,
 *                     int32_t acc[4]);
 *   acc[j] += sum over groups g of the four products of output j (w + g * w_stride + 4 j).
 *   22 instructions per group (16 MACs), 21 when unrolled by two.
 * void sf_dsp_conv_mac2x2_s<S>(const int8_t* w, const uint32_t* cols, uint32_t groups,
 *                              int32_t acc[4]);
 *   Two outputs (w, w + 4) of two pixels; cols interleaved per group: pixel 0's two words,
 *   then pixel 1's. acc = {o0 p0, o0 p1, o1 p0, o1 p1}. S = the weight stride in bytes
 *   (4 x channels), an immediate of the post-indexed LDRD: 16 instructions per group.
 * void sf_dsp_conv_mac2x2(const int8_t* w, const uint32_t* cols, uint32_t groups, int32_t acc[4],
 *                         uint32_t w_stride);
 *   The same for any stride: 18 instructions per group.
 * groups must be >= 1. */
  .syntax unified
  .thumb
  .text

  .global sf_dsp_fc_mac4
  .type sf_dsp_fc_mac4, %function
  .thumb_func
sf_dsp_fc_mac4:
  push {r4-r11, lr}
  ldr lr, [sp, #36]           /* acc */
  ldm lr, {r8-r11}
  add r2, r1, r2, lsl #3      /* x end: 8 bytes (two lane words) per group */
  .macro FC_GROUP
  ldrd r4, r5, [r1], #8       /* x (x0, x2), (x1, x3) */
  ldrd r6, r7, [r0]           /* outputs 0, 1 */
  sxtb16 r12, r6
  smlad r8, r12, r4, r8
  sxtb16 r6, r6, ror #8
  smlad r8, r6, r5, r8
  sxtb16 r12, r7
  smlad r9, r12, r4, r9
  sxtb16 r7, r7, ror #8
  smlad r9, r7, r5, r9
  ldrd r6, r7, [r0, #8]       /* outputs 2, 3 */
  add r0, r0, r3
  sxtb16 r12, r6
  smlad r10, r12, r4, r10
  sxtb16 r6, r6, ror #8
  smlad r10, r6, r5, r10
  sxtb16 r12, r7
  smlad r11, r12, r4, r11
  sxtb16 r7, r7, ror #8
  smlad r11, r7, r5, r11
  .endm
  sub r12, r2, r1
  tst r12, #8                 /* an odd number of groups: one first */
  beq 1f
  FC_GROUP
  cmp r1, r2
  beq 2f
1:
  FC_GROUP
  FC_GROUP
  cmp r1, r2
  bne 1b
2:
  ldr lr, [sp, #36]
  stm lr, {r8-r11}
  pop {r4-r11, pc}
  .size sf_dsp_fc_mac4, .-sf_dsp_fc_mac4

/* acc: r10 = o0 p0, r11 = o0 p1, lr = o1 p0, r3 = o1 p1 (the acc pointer waits on the stack). */
  .macro CONV_GROUP_IMM stride
  ldm r1!, {r4-r7}            /* pixel 0: r4, r5; pixel 1: r6, r7 */
  ldrd r8, r9, [r0], #\stride /* outputs 0 and 1 */
  sxtb16 r12, r8
  smlad r10, r12, r4, r10
  smlad r11, r12, r6, r11
  sxtb16 r8, r8, ror #8
  smlad r10, r8, r5, r10
  smlad r11, r8, r7, r11
  sxtb16 r12, r9
  smlad lr, r12, r4, lr
  smlad r3, r12, r6, r3
  sxtb16 r9, r9, ror #8
  smlad lr, r9, r5, lr
  smlad r3, r9, r7, r3
  .endm

  .macro CONV_FN stride
  .global sf_dsp_conv_mac2x2_s\stride
  .type sf_dsp_conv_mac2x2_s\stride, %function
  .thumb_func
sf_dsp_conv_mac2x2_s\stride:
  push {r3-r11, lr}           /* r3 (acc) saved at [sp] */
  ldm r3, {r10, r11}
  ldr lr, [r3, #8]
  ldr r3, [r3, #12]
  add r2, r1, r2, lsl #4      /* cols end: 16 bytes per group */
  sub r12, r2, r1
  tst r12, #16
  beq 1f
  CONV_GROUP_IMM \stride
  cmp r1, r2
  beq 2f
1:
  CONV_GROUP_IMM \stride
  CONV_GROUP_IMM \stride
  cmp r1, r2
  bne 1b
2:
  ldr r12, [sp]
  stm r12, {r10, r11, lr}
  str r3, [r12, #12]
  pop {r3-r11, pc}
  .size sf_dsp_conv_mac2x2_s\stride, .-sf_dsp_conv_mac2x2_s\stride
  .endm

  CONV_FN 32
  CONV_FN 64
  CONV_FN 128
  CONV_FN 256

/* Any stride (5th argument on the stack). acc: r10 = o0 p0, r11 = o0 p1, r12 = o1 p0,
 * lr = o1 p1; weights widened into r6 (o0 lo), r7 (o0 hi), r8 (o1 lo), r9 (o1 hi). */
  .global sf_dsp_conv_mac2x2
  .type sf_dsp_conv_mac2x2, %function
  .thumb_func
sf_dsp_conv_mac2x2:
  push {r3-r11, lr}           /* r3 (acc) at [sp]; the stride at [sp, #40] */
  ldm r3, {r10, r11, r12, lr}
  add r2, r1, r2, lsl #4
  ldr r3, [sp, #40]
1:
  ldrd r6, r8, [r0]
  add r0, r0, r3
  sxtb16 r7, r6, ror #8
  sxtb16 r6, r6
  sxtb16 r9, r8, ror #8
  sxtb16 r8, r8
  ldrd r4, r5, [r1], #8       /* pixel 0 */
  smlad r10, r6, r4, r10
  smlad r10, r7, r5, r10
  smlad r12, r8, r4, r12
  smlad r12, r9, r5, r12
  ldrd r4, r5, [r1], #8       /* pixel 1 */
  smlad r11, r6, r4, r11
  smlad r11, r7, r5, r11
  smlad lr, r8, r4, lr
  smlad lr, r9, r5, lr
  cmp r1, r2
  bne 1b
  ldr r3, [sp]
  stm r3, {r10, r11, r12, lr}
  pop {r3-r11, pc}
  .size sf_dsp_conv_mac2x2, .-sf_dsp_conv_mac2x2
